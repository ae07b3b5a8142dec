"""Reading the YAML files users write (config, semantic map, occupancy map, scenario)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from vgpn_bt.text_file import NotUtf8, decode_utf8


class YamlFileError(Exception):
    """The file cannot be read or is not valid YAML; the message says which, and where."""


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading ``1e-40`` as a number as YAML 1.2 (and people) do.

    YAML 1.1's float needs a decimal point (``1.0e-40``); without one PyYAML reads a string,
    which a field that wants a number then refuses.
    """


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def read_yaml(path: Path) -> Any:
    """The parsed document of a YAML file.

    Args:
        path: the file (UTF-8).

    Returns:
        Whatever the document holds (callers validate its shape).

    Raises:
        YamlFileError: "cannot read: <reason>", "not UTF-8: byte 0xNN at byte offset N" or
            "not valid YAML at line L, column C: <problem>".
    """
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise YamlFileError(f"cannot read: {error.strerror or error}") from None
    try:
        text = decode_utf8(data)
    except NotUtf8 as error:
        raise YamlFileError(str(error)) from None
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise YamlFileError(f"not valid YAML{where}: {error}") from None
