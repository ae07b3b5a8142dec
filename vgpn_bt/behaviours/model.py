"""The Groot2 ``<TreeNodesModel>``: every registered node and its ports, written into tree files.

Generated from the registry (``vgpn tree model --write trees/*.xml``), so an editor knows every
node, port and parameter; the loader ignores the block. BehaviorTree.CPP built-ins that keep
their standard attributes are left out (Groot2 knows them).
"""

from __future__ import annotations

import re
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

from vgpn_bt.behaviours.registry import NodeRegistry

_BLOCK = re.compile(r"[ \t]*<TreeNodesModel>.*?</TreeNodesModel>[ \t]*\n?", re.DOTALL)
_TYPES = {str: "std::string", int: "int", float: "double", bool: "bool"}


def tree_nodes_model(registry: NodeRegistry, *, indent: str = "  ") -> str:
    """The ``<TreeNodesModel>`` element as text (ending with a newline)."""
    lines = [f"{indent}<TreeNodesModel>"]
    for node_type in registry:
        if node_type.standard:
            continue
        lines.append(f"{indent * 2}<{node_type.kind} ID={quoteattr(node_type.tag)}>")
        for param in node_type.params:
            default = ("" if param.default is None  # required, or optional with none
                       else f" default={quoteattr(_text(param.default))}")
            lines.append(
                f"{indent * 3}<input_port name={quoteattr(param.name)} "
                f"type={quoteattr(_TYPES.get(param.type, param.type.__name__))}{default}>"
                f"{escape(param.description)}</input_port>"
            )
        for port in node_type.ports:
            element = "input_port" if port.direction == "input" else "output_port"
            lines.append(
                f"{indent * 3}<{element} name={quoteattr(port.name)} "
                f"default={quoteattr('{' + port.key + '}')}>{escape(port.description)}"
                f"</{element}>"
            )
        lines.append(f"{indent * 2}</{node_type.kind}>")
    lines.append(f"{indent}</TreeNodesModel>")
    return "\n".join(lines) + "\n"


def _text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def with_model(text: str, registry: NodeRegistry) -> str:
    """``text`` (a tree file) with its TreeNodesModel replaced, or inserted before ``</root>``."""
    block = tree_nodes_model(registry)
    if _BLOCK.search(text):
        return _BLOCK.sub(lambda _: block, text, count=1)
    closing = text.rindex("</root>")
    return text[:closing] + "\n" + block + text[closing:]


def model_is_current(path: str | Path, registry: NodeRegistry) -> bool:
    """Whether the file carries exactly the model the registry generates."""
    text = Path(path).read_text(encoding="utf-8")
    return with_model(text, registry) == text and bool(_BLOCK.search(text))


def write_model(path: str | Path, registry: NodeRegistry) -> bool:
    """Write the model into a tree file.

    Returns:
        True when the file changed.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    updated = with_model(text, registry)
    if updated == text:
        return False
    path.write_text(updated, encoding="utf-8")
    return True
