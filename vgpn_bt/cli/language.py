"""``vgpn parse TEXT``: language understanding from the command line (DESIGN.md §5)."""

from __future__ import annotations

import argparse

from vgpn_bt.cli import CommandResult, add_command
from vgpn_bt.cli.vocabulary_options import add_vocabulary_options, vocabulary_from_args


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``vgpn parse``."""
    parse = add_command(
        subparsers,
        "parse",
        handler=parse_command,
        help="parse a spoken or typed command into an instruction",
    )
    parse.add_argument("text", nargs="+", help="the command (several words may be given)")
    add_vocabulary_options(parse)


def parse_command(args: argparse.Namespace) -> CommandResult:
    """Parse ``args.text``; exit 1 when it is not understood.

    Raises:
        BadInput: the semantic map or vocabulary file cannot be read.
    """
    from vgpn_bt.language.parser import CommandParser

    parser = CommandParser(vocabulary=vocabulary_from_args(args))
    result = parser.parse(" ".join(args.text))
    if result.ok:
        text = f"{result.canonical}\n  shape: {result.shape}\n  template: {result.template}"
    else:
        text = f"not understood: {result.error}"
    return CommandResult(payload=result.to_json(), text=text, ok=result.ok)
