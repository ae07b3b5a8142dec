"""One parser, and so one spaCy load, for the whole language test session."""

import pytest

from vgpn_bt.language.parser import CommandParser


@pytest.fixture(scope="session")
def parser() -> CommandParser:
    parser = CommandParser()
    parser.load()
    return parser
