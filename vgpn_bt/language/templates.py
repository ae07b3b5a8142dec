"""The template table: shape string -> instruction template, read from a YAML file.

A template is a shape string with markers: ``KEY=SLOT__DEP`` says that the token at that node
fills SLOT (see :data:`vgpn_bt.language.slots.SLOTS`). Removing the markers gives the shape the
row matches. A row also names the action, and may fix slots with ``set``::

    - name: goto-object
      action: goto
      template: V=verb__ROOT(to__prep(obj=object__pobj(det=determiner__det)))
      example: go to that chair
      canonical: goto(chair, that)

A new sentence form is a new row; no code changes. ``example`` and ``canonical`` document the
row and are checked by the tests (the example must parse to the row's shape).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from vgpn_bt.language.instruction import ACTIONS
from vgpn_bt.language.shape import child_runs, roots
from vgpn_bt.language.slots import SLOTS, Frame

TEMPLATES_PATH = Path(__file__).with_name("templates.yaml")

_LABEL = re.compile(r"(?P<key>[^_=(),\s][^=(),\s]*?|_)(?:=(?P<slot>[a-z]+))?__(?P<dep>[^(),\s]+)")


class TemplateError(ValueError):
    """A template file or row that breaks the format; the message names the file and row."""


@dataclass(frozen=True)
class TemplateNode:
    """One node of a template: its key, dependency label, slot marker and children."""

    key: str
    dep: str
    slot: str | None
    children: tuple[TemplateNode, ...]

    @property
    def shape(self) -> str:
        """The shape string this node matches (markers removed)."""
        label = f"{self.key}__{self.dep}"
        if not self.children:
            return label
        return f"{label}({','.join(child.shape for child in self.children)})"


@dataclass(frozen=True)
class Template:
    """One row of the table.

    Args:
        name: a unique name, reported as ``template`` in parse results.
        action: the instruction's action.
        roots: the template tree (one per sentence; commands have one).
        fixed: slots the row fills itself (``set:``).
        example: a sentence of this form.
        canonical: the canonical string of the example.
    """

    name: str
    action: str
    roots: tuple[TemplateNode, ...]
    fixed: tuple[tuple[str, str], ...] = ()
    example: str | None = None
    canonical: str | None = None

    @property
    def shape(self) -> str:
        """The shape string this row matches."""
        return " ".join(root.shape for root in self.roots)

    def fill(self, doc: Any, key_of: Callable[[str], str | None]) -> Frame:
        """The frame of a parse whose shape is this row's shape.

        Raises:
            NotUnderstood: a one-word slot filled twice.
        """
        frame = Frame(action=self.action)
        for slot, word in self.fixed:
            frame.put(slot, word)
        for token, node in zip(roots(doc), self.roots, strict=True):
            _fill_node(frame, token, node, key_of)
        return frame


def _fill_node(frame: Frame, token: Any, node: TemplateNode, key_of) -> None:
    if node.slot is not None:
        frame.put(node.slot, token.text)
    runs = list(child_runs(token, key_of))
    for (_shape, run), child in zip(runs, node.children, strict=True):
        for member in run:
            _fill_node(frame, member, child, key_of)


class TemplateTable:
    """Shape string -> template; a dictionary lookup per parse.

    Args:
        templates: the rows; no two may share a shape.

    Raises:
        TemplateError: two rows with one shape, or two with one name.
    """

    def __init__(self, templates: list[Template], *, source: str = "<templates>") -> None:
        self.source = source
        self.templates = tuple(templates)
        self._by_shape: dict[str, Template] = {}
        names = set()
        for template in templates:
            if template.name in names:
                raise TemplateError(f"{source}: two rows named {template.name!r}")
            names.add(template.name)
            clash = self._by_shape.get(template.shape)
            if clash is not None:
                raise TemplateError(
                    f"{source}: rows {clash.name!r} and {template.name!r} have one shape "
                    f"{template.shape}"
                )
            self._by_shape[template.shape] = template

    def match(self, shape: str) -> Template | None:
        """The row for a shape string, or None."""
        return self._by_shape.get(shape)

    def __len__(self) -> int:
        return len(self.templates)

    @classmethod
    def load(cls, path: str | Path | None = None) -> TemplateTable:
        """Read a template file (default: the package's ``templates.yaml``).

        Raises:
            TemplateError: the file is missing or not YAML, or a row is malformed; the message
                names the file and the row.
        """
        path = Path(path) if path is not None else TEMPLATES_PATH
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as error:
            raise TemplateError(f"{path}: cannot read templates: {error}") from error
        rows = data.get("templates") if isinstance(data, dict) else None
        if not isinstance(rows, list):
            raise TemplateError(f"{path}: expected a top-level 'templates:' list")
        templates = [_row(row, index, path) for index, row in enumerate(rows)]
        return cls(templates, source=str(path))


def _row(row: Any, index: int, path: Path) -> Template:
    where = f"{path}: templates[{index}]"
    if not isinstance(row, dict):
        raise TemplateError(f"{where}: expected a mapping")
    name = row.get("name")
    where = f"{where} ({name})" if name else where
    for field in ("name", "action", "template"):
        if not isinstance(row.get(field), str):
            raise TemplateError(f"{where}: field {field!r} must be a string")
    if row["action"] not in ACTIONS:
        raise TemplateError(f"{where}: action {row['action']!r} is not one of {ACTIONS}")
    fixed = row.get("set", {}) or {}
    if not isinstance(fixed, dict) or any(slot not in SLOTS for slot in fixed):
        raise TemplateError(f"{where}: 'set' must map slots among {SLOTS} to words")
    try:
        nodes = parse_template(row["template"])
    except ValueError as error:
        raise TemplateError(f"{where}: template: {error}") from error
    return Template(
        name=row["name"],
        action=row["action"],
        roots=nodes,
        fixed=tuple((slot, str(word)) for slot, word in fixed.items()),
        example=row.get("example"),
        canonical=row.get("canonical"),
    )


def parse_template(text: str) -> tuple[TemplateNode, ...]:
    """A marked template string as trees (one per space-separated sentence).

    Raises:
        ValueError: unbalanced brackets, a bad label, or an unknown slot.
    """
    return tuple(_Reader(part).tree() for part in text.split())


class _Reader:
    """A recursive-descent reader for ``KEY[=SLOT]__DEP(child,child...)``."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.at = 0

    def tree(self) -> TemplateNode:
        node = self._node()
        if self.at != len(self.text):
            raise ValueError(f"unexpected {self.text[self.at]!r} at character {self.at}")
        return node

    def _node(self) -> TemplateNode:
        start = self.at
        while self.at < len(self.text) and self.text[self.at] not in "(),":
            self.at += 1
        match = _LABEL.fullmatch(self.text[start : self.at])
        if match is None:
            raise ValueError(f"bad node {self.text[start : self.at]!r} at character {start}")
        slot = match["slot"]
        if slot is not None and slot not in SLOTS:
            raise ValueError(f"unknown slot {slot!r}; slots are {SLOTS}")
        children = []
        if self.at < len(self.text) and self.text[self.at] == "(":
            self.at += 1
            children.append(self._node())
            while self.at < len(self.text) and self.text[self.at] == ",":
                self.at += 1
                children.append(self._node())
            if self.at >= len(self.text) or self.text[self.at] != ")":
                raise ValueError(f"missing ')' at character {self.at}")
            self.at += 1
        return TemplateNode(match["key"], match["dep"], slot, tuple(children))
