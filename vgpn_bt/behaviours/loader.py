"""Load a BehaviorTree.CPP-style XML tree file against an explicit :class:`NodeRegistry`.

The format is BehaviorTree.CPP v4's (and so Groot2's)::

    <root BTCPP_format="4" main_tree_to_execute="Main">
      <include path="subtrees.xml"/>
      <BehaviorTree ID="Main">
        <Sequence name="interaction">
          <ListenForCommand name="listen"/>
          <Say name="greet" prompt="listening"/>
          <SubTree ID="Apologise" name="no_person" reason="cant_see_you"/>
        </Sequence>
      </BehaviorTree>
      <TreeNodesModel> ... </TreeNodesModel>   (ignored by the loader, read by editors)
    </root>

* Every node needs a ``name``, unique in the built tree (names inside a ``SubTree`` instance are
  prefixed ``<instance>/``).
* An attribute naming a port takes a blackboard key ``{/speech/transcript}``; an attribute naming
  a parameter takes a constant converted to the parameter's type.
* ``<SubTree ID=... name=... x="...">`` instantiates a template; inside it, an attribute written
  exactly ``{x}`` is replaced by the SubTree's ``x`` (a constant or a key).

We read the file ourselves rather than through ``py_trees.parsers.behaviour_tree_xml``: that
parser uses ElementTree (no line numbers for errors), names unnamed nodes with UUIDs, cannot
express our injected services without its auto-registry, and its ports reject ``None``. The
format is the same, so a file also opens in Groot2.
"""

from __future__ import annotations

import codecs
import re
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees

from vgpn_bt.behaviours.registry import NodeRegistry
from vgpn_bt.text_file import NotUtf8, decode_utf8

_KEY = re.compile(r"^\{([^{}]+)\}$")
_RESERVED_ATTRIBUTES = {"name", "ID", "_description"}
_DECLARED_ENCODING = re.compile(rb"""^<\?xml[^>]*?\sencoding\s*=\s*["']([^"']*)["']""")
_UTF8_NAMES = {"utf-8", "utf8", "us-ascii", "ascii"}  # ASCII text is UTF-8 too

MAX_NODES = 10_000
"""The most nodes a tree file may expand to. The shipped vgpn.xml builds 114 and takes 7 ms, so
10 000 is ~90x any real tree (about 0.7 s to build), while SubTrees instantiated inside SubTrees
multiply: 30 levels of two SubTrees each would build 2^31 nodes (some 40 hours at that rate)."""

MAX_DEPTH = 100
"""The deepest a tree may nest, counting each node and each SubTree instance as a level. vgpn.xml
is 18 deep; building and ticking recurse once per level, and Python stops near 1000 frames."""


class TreeFileError(ValueError):
    """A tree file that cannot be built; the message names the file, the line and the tag.

    Args:
        path: the file.
        line: 1-based line of the offending element (0 when unknown).
        tag: the element's tag ('' when not about one element).
        problem: what is wrong.
    """

    def __init__(self, path: str, line: int, tag: str, problem: str) -> None:
        self.path = path
        self.line = line
        self.tag = tag
        self.problem = problem
        where = f"{path}:{line}" if line else path
        what = f" <{tag}>" if tag else ""
        super().__init__(f"{where}:{what} {problem}")


@dataclass
class Element:
    """An XML element with the place it came from."""

    tag: str
    attributes: dict[str, str]
    path: str
    line: int
    children: list[Element] = field(default_factory=list)

    def error(self, problem: str) -> TreeFileError:
        return TreeFileError(self.path, self.line, self.tag, problem)


def parse_xml(text: str, *, path: str) -> Element:
    """Parse XML text into :class:`Element` objects that keep their line numbers.

    Raises:
        TreeFileError: the text is not well-formed XML.
    """
    parser = xml.parsers.expat.ParserCreate()
    stack: list[Element] = []
    roots: list[Element] = []

    def start(tag: str, attributes: dict[str, str]) -> None:
        element = Element(tag, dict(attributes), path, parser.CurrentLineNumber)
        if stack:
            stack[-1].children.append(element)
        else:
            roots.append(element)
        stack.append(element)

    def end(tag: str) -> None:
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(text, True)
    except xml.parsers.expat.ExpatError as error:
        raise TreeFileError(path, error.lineno, "", f"not well-formed XML: {error}") from None
    return roots[0]


def decode_tree_file(data: bytes, *, path: str) -> str:
    """The text of a tree file's bytes, which must be UTF-8.

    BehaviorTree.CPP and Groot2 read tree files with tinyxml2, which knows only UTF-8 whatever the
    XML declaration says, so another encoding (declared or not) is refused rather than read here
    as text that differs from what they show.

    Raises:
        TreeFileError: a UTF-16/32 file, a declared encoding other than UTF-8, bytes not UTF-8.
    """
    advice = "tree files are UTF-8 (as BehaviorTree.CPP and Groot2 read them): save it as UTF-8"
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    nul = data.find(b"\x00")
    if nul >= 0:
        raise TreeFileError(
            path, data.count(b"\n", 0, nul) + 1, "",
            f"holds a NUL byte at byte offset {nul} (UTF-16 or UTF-32?); {advice}",
        )
    declared = _DECLARED_ENCODING.match(data)
    if declared and declared.group(1).decode("ascii", "replace").lower() not in _UTF8_NAMES:
        raise TreeFileError(
            path, 1, "", f"declares encoding {declared.group(1).decode('ascii', 'replace')!r}; "
            f"{advice}",
        )
    try:
        return decode_utf8(data)
    except NotUtf8 as error:
        raise TreeFileError(path, error.line, "", f"is {error}; {advice}") from None


@dataclass
class TreeDocument:
    """The templates of a tree file and its includes.

    Attributes:
        path: the main file.
        main_tree: the ID of the tree to build.
        templates: ID -> ``<BehaviorTree>`` element (from this file and its includes).
    """

    path: str
    main_tree: str
    templates: dict[str, Element]


def read_document(
    path: str | Path, *, text: str | None = None, require_main: bool = True
) -> TreeDocument:
    """Read a tree file (and the files it includes).

    Args:
        path: the file; with ``text`` given, only names the source in messages and resolves
            relative includes.
        text: the XML itself instead of reading ``path``.
        require_main: False accepts a subtree library (no main tree; ``main_tree`` is "").

    Raises:
        TreeFileError: unreadable file, bad XML, bad structure, duplicate tree IDs.
    """
    templates: dict[str, Element] = {}
    root = _read_into(Path(path), templates, text=text, seen=set())
    if not templates:
        raise root.error("holds no <BehaviorTree> (nor includes a file that does)")
    main = root.attributes.get("main_tree_to_execute")
    if main is None:
        own = [child for child in root.children if child.tag == "BehaviorTree"]
        if len(own) != 1 and not require_main:
            return TreeDocument(path=str(path), main_tree="", templates=templates)
        if len(own) != 1:
            raise root.error(
                "has no main_tree_to_execute and does not hold exactly one <BehaviorTree>"
            )
        main = own[0].attributes["ID"]
    if main not in templates:
        raise root.error(f"main_tree_to_execute={main!r} names no <BehaviorTree>")
    return TreeDocument(path=str(path), main_tree=main, templates=templates)


def _read_into(
    path: Path, templates: dict[str, Element], *, text: str | None, seen: set[Path]
) -> Element:
    if text is None:
        try:
            data = path.read_bytes()
        except OSError as error:
            raise TreeFileError(str(path), 0, "", f"cannot be read: {error.strerror}") from None
        text = decode_tree_file(data, path=str(path))
    seen.add(path.resolve())
    root = parse_xml(text, path=str(path))
    if root.tag != "root":
        raise root.error("the top element must be <root>")
    for child in root.children:
        if child.tag == "include":
            target = child.attributes.get("path")
            if not target:
                raise child.error("needs a path attribute")
            included = (path.parent / target).resolve()
            if included in seen:
                continue
            if not included.is_file():
                raise child.error(f"includes {target!r}, which does not exist ({included})")
            _read_into(included, templates, text=None, seen=seen)
        elif child.tag == "BehaviorTree":
            tree_id = child.attributes.get("ID")
            if not tree_id:
                raise child.error("needs an ID attribute")
            if tree_id in templates:
                other = templates[tree_id]
                raise child.error(
                    f"ID {tree_id!r} is already defined at {other.path}:{other.line}"
                )
            if len(child.children) != 1:
                raise child.error(f"must hold exactly one node, holds {len(child.children)}")
            templates[tree_id] = child
        elif child.tag == "TreeNodesModel":
            continue
        else:
            raise child.error(
                "is not allowed under <root> (expected BehaviorTree, include, TreeNodesModel)"
            )
    return root


@dataclass
class LoadedTree:
    """A built tree and where each node came from.

    Attributes:
        root: the root behaviour.
        path: the main file.
        sources: node name -> (file, line).
        tags: node name -> tag.
    """

    root: py_trees.behaviour.Behaviour
    path: str
    sources: dict[str, tuple[str, int]]
    tags: dict[str, str]

    def node(self, name: str) -> py_trees.behaviour.Behaviour:
        """The node called ``name``.

        Raises:
            KeyError: no such node.
        """
        for behaviour in self.root.iterate():
            if behaviour.name == name:
                return behaviour
        raise KeyError(f"{self.path} has no node named {name!r}")


class _Builder:
    def __init__(self, document: TreeDocument, registry: NodeRegistry) -> None:
        self.document = document
        self.registry = registry
        self.sources: dict[str, tuple[str, int]] = {}
        self.tags: dict[str, str] = {}
        self.built = 0  # nodes started so far, counted before their children are built

    def build_template(
        self,
        tree_id: str,
        *,
        prefix: str,
        substitutions: dict[str, str],
        stack: tuple[str, ...],
        depth: int,
    ) -> py_trees.behaviour.Behaviour:
        template = self.document.templates[tree_id]
        return self.build(
            template.children[0], prefix=prefix, substitutions=substitutions,
            stack=(*stack, tree_id), depth=depth,
        )

    def build(
        self,
        element: Element,
        *,
        prefix: str,
        substitutions: dict[str, str],
        stack: tuple[str, ...],
        depth: int,
    ) -> py_trees.behaviour.Behaviour:
        """Build ``element`` (``depth`` levels below the root) and everything under it."""
        attributes = {
            key: self._substitute(value, substitutions)
            for key, value in element.attributes.items()
            if not key.startswith("_")
        }
        name = attributes.pop("name", "").strip()
        if not name:
            raise element.error("has no name attribute (every node must be named)")
        full_name = f"{prefix}{name}"
        if depth > MAX_DEPTH:
            raise element.error(
                f"nests the tree deeper than {MAX_DEPTH} levels ({self._chain(stack)})"
            )
        if element.tag == "SubTree":
            return self._build_subtree(element, full_name, attributes, stack, depth + 1)
        self.built += 1
        if self.built > MAX_NODES:
            raise element.error(
                f"makes the tree larger than {MAX_NODES} nodes ({self._chain(stack)}): "
                "SubTrees instantiated inside SubTrees multiply"
            )
        node_type = self.registry.get(element.tag)
        if node_type is None:
            raise element.error(
                f"is not a known node (name {name!r}); known nodes: "
                f"{', '.join(self.registry.tags())}, SubTree"
            )
        count = len(element.children)
        if node_type.max_children is not None and count > node_type.max_children:
            raise element.error(
                f"{node_type.kind} nodes take at most {node_type.max_children} child, has {count}"
            )
        if count < node_type.min_children:
            raise element.error(f"{node_type.kind} nodes need a child, has none")
        remap, params = self._arguments(element, node_type, attributes)
        children = [
            self.build(
                child, prefix=prefix, substitutions=substitutions, stack=stack, depth=depth + 1
            )
            for child in element.children
        ]
        if full_name in self.sources:
            other_file, other_line = self.sources[full_name]
            raise element.error(
                f"name {full_name!r} is already used at {other_file}:{other_line}"
            )
        self.sources[full_name] = (element.path, element.line)
        self.tags[full_name] = element.tag
        try:
            return node_type.build(name=full_name, children=children, remap=remap, **params)
        except (TypeError, ValueError, KeyError) as error:
            raise element.error(f"cannot be built: {error}") from None

    def _build_subtree(
        self,
        element: Element,
        full_name: str,
        attributes: dict[str, str],
        stack: tuple[str, ...],
        depth: int,
    ) -> py_trees.behaviour.Behaviour:
        tree_id = attributes.pop("ID", None)
        if not tree_id:
            raise element.error("needs an ID attribute naming a <BehaviorTree>")
        if tree_id not in self.document.templates:
            raise element.error(
                f"ID {tree_id!r} names no <BehaviorTree>; defined: "
                f"{', '.join(sorted(self.document.templates))}"
            )
        if tree_id in stack:
            raise element.error(f"instantiates {tree_id!r} inside itself ({' -> '.join(stack)})")
        if element.children:
            raise element.error("takes no children")
        attributes.pop("_autoremap", None)
        return self.build_template(
            tree_id, prefix=f"{full_name}/", substitutions=attributes, stack=stack, depth=depth
        )

    @staticmethod
    def _chain(stack: tuple[str, ...]) -> str:
        """Where an element sits, for messages: the trees instantiated to reach it."""
        return f"SubTree chain {' -> '.join(stack)}" if len(stack) > 1 else f"in {stack[0]!r}"

    @staticmethod
    def _substitute(value: str, substitutions: dict[str, str]) -> str:
        match = _KEY.match(value.strip())
        if match and match.group(1) in substitutions:
            return substitutions[match.group(1)]
        return value

    @staticmethod
    def _arguments(
        element: Element, node_type: Any, attributes: dict[str, str]
    ) -> tuple[dict[str, str], dict[str, Any]]:
        ports = {port.name: port for port in node_type.ports}
        params = {param.name: param for param in node_type.params}
        remap: dict[str, str] = {}
        values: dict[str, Any] = {}
        for key, raw in attributes.items():
            if key in ports:
                match = _KEY.match(raw.strip())
                if not match:
                    raise element.error(
                        f"port {key!r} takes a blackboard key like {{{ports[key].key}}}, "
                        f"got {raw!r}"
                    )
                target = match.group(1).strip()
                remap[key] = target if target.startswith("/") else f"/{target}"
            elif key in params:
                if _KEY.match(raw.strip()):
                    raise element.error(
                        f"parameter {key!r} takes a constant, got the unresolved {raw!r}"
                    )
                try:
                    values[key] = params[key].convert(raw)
                except ValueError as error:
                    raise element.error(f"parameter {key!r}: {error}") from None
            elif key not in _RESERVED_ATTRIBUTES:
                known = sorted([*ports, *params])
                raise element.error(
                    f"has no port or parameter {key!r} (known: {', '.join(known) or 'none'})"
                )
        for param in params.values():
            if param.name not in values:
                if param.required:
                    raise element.error(f"needs the parameter {param.name!r}: {param.description}")
                values[param.name] = param.default
        return remap, values


def load_tree(
    path: str | Path, registry: NodeRegistry, *, text: str | None = None
) -> LoadedTree:
    """Build the main tree of a tree file.

    Args:
        path: the tree file (with ``text``: the name used in messages and for includes).
        registry: the tags available (see :func:`vgpn_bt.behaviours.nodes.build_registry`).
        text: XML to build instead of the file's content.

    Returns:
        The built tree.

    Raises:
        TreeFileError: the message names the file, the line and the tag.
    """
    document = read_document(path, text=text)
    builder = _Builder(document, registry)
    root = builder.build_template(
        document.main_tree, prefix="", substitutions={}, stack=(), depth=1
    )
    return LoadedTree(root=root, path=str(path), sources=builder.sources, tags=builder.tags)
