"""Reading the YAML files users write (config, semantic map, occupancy map, scenario)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


class YamlFileError(Exception):
    """The file cannot be read or is not valid YAML; the message says which, and where."""


def read_yaml(path: Path) -> Any:
    """The parsed document of a YAML file.

    Args:
        path: the file.

    Returns:
        Whatever the document holds (callers validate its shape).

    Raises:
        YamlFileError: "cannot read: <reason>" or "not valid YAML at line L, column C: <problem>".
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as error:
        raise YamlFileError(f"cannot read: {error.strerror or error}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise YamlFileError(f"not valid YAML{where}: {error}") from None
