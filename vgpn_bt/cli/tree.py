"""``vgpn tree``: check, render and document interaction-flow files (trees/*.xml)."""

from __future__ import annotations

import argparse
from pathlib import Path

from vgpn_bt.cli import BadInput, CommandFailed, CommandResult, add_command, add_group


def register(subparsers: argparse._SubParsersAction) -> None:
    group = add_group(subparsers, "tree", help="check, render and document tree files")
    check = add_command(group, "check", handler=check_command,
                        help="build a tree file against the node registry and report problems")
    check.add_argument("files", nargs="+", metavar="FILE")
    check.add_argument("--config", metavar="CONFIG.yaml",
                       help="check motion constants against this robot config's caps "
                       "(navigation.max_move_m, max_turn_deg, max_backup_m; default: their "
                       "defaults, 10 m, 360 degrees, 2 m)")
    render = add_command(group, "render", handler=render_command,
                         help="draw a tree file: ASCII on stdout, or a PNG/SVG with --out")
    render.add_argument("file", metavar="FILE")
    render.add_argument("--out", metavar="PNG", help="write an image (.png, .svg or .dot)")
    model = add_command(group, "model", handler=model_command,
                        help="print the Groot2 TreeNodesModel generated from the registry")
    model.add_argument("--write", nargs="+", metavar="FILE",
                       help="replace (or add) the TreeNodesModel block in these tree files")
    add_command(group, "nodes", handler=nodes_command,
                help="list every node a tree file may use, with its ports and parameters")


def _load(path: str, services=None):
    from vgpn_bt.behaviours.loader import TreeFileError, load_tree
    from vgpn_bt.behaviours.nodes import build_registry

    try:
        return load_tree(path, build_registry(services))
    except TreeFileError as error:
        raise BadInput(str(error)) from None


def _check_services(config_path: str | None):
    """The services a checked tree is built with: the config's motion caps, if one is given.

    Raises:
        BadInput: the config is bad (the message names the file and the field).
    """
    from vgpn_bt.behaviours.services import Services
    from vgpn_bt.config import ConfigError, load_config

    if config_path is None:
        return Services()
    try:
        return Services(motion_limits=load_config(config_path).motion_limits)
    except ConfigError as error:
        raise BadInput(str(error)) from None


def check_command(args: argparse.Namespace) -> CommandResult:
    from vgpn_bt.behaviours.loader import TreeFileError, read_document
    from vgpn_bt.behaviours.model import model_is_current
    from vgpn_bt.behaviours.nodes import build_registry

    services = _check_services(args.config)
    reports = []
    lines = []
    for path in args.files:
        try:
            document = read_document(path, require_main=False)
        except TreeFileError as error:
            raise BadInput(str(error)) from None
        if not document.main_tree:
            current = model_is_current(path, build_registry())
            reports.append({"file": path, "ok": True, "library": sorted(document.templates),
                            "model_current": current})
            lines.append(f"{path}: subtree library ({', '.join(sorted(document.templates))}); "
                         "checked where a main tree instantiates them")
            continue
        loaded = _load(path, services)
        current = model_is_current(path, build_registry())
        leaves = sum(1 for node in loaded.root.iterate() if not node.children)
        reports.append({"file": path, "ok": True, "nodes": len(loaded.sources), "leaves": leaves,
                        "model_current": current})
        note = "" if current else " (TreeNodesModel missing or stale: run vgpn tree model --write)"
        lines.append(f"{path}: ok, {len(loaded.sources)} nodes{note}")
    return CommandResult(payload={"files": reports}, text="\n".join(lines))


def render_command(args: argparse.Namespace) -> CommandResult:
    import py_trees

    loaded = _load(args.file)
    if not args.out:
        text = py_trees.display.ascii_tree(loaded.root)
        return CommandResult(payload={"file": args.file, "ascii": text}, text=text)
    out = Path(args.out)
    dot = py_trees.display.dot_tree(loaded.root, with_blackboard_variables=False).to_string()
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix == ".dot":
        out.write_text(dot, encoding="utf-8")
    else:
        try:
            import pygraphviz
        except ImportError as error:
            raise CommandFailed(f"rendering {out.suffix} needs pygraphviz: {error}") from None
        graph = pygraphviz.AGraph(string=dot)
        graph.draw(str(out), prog="dot", format=out.suffix.lstrip(".") or "png")
    return CommandResult(payload={"file": args.file, "out": str(out)}, text=f"wrote {out}")


def model_command(args: argparse.Namespace) -> CommandResult:
    from vgpn_bt.behaviours.loader import TreeFileError, read_document
    from vgpn_bt.behaviours.model import tree_nodes_model, write_model
    from vgpn_bt.behaviours.nodes import build_registry

    registry = build_registry()
    if not args.write:
        model = tree_nodes_model(registry)
        return CommandResult(payload={"model": model}, text=model)
    changed = []
    for path in args.write:
        try:
            read_document(path, require_main=False)
        except TreeFileError as error:
            raise BadInput(str(error)) from None
        if write_model(path, registry):
            changed.append(path)
    text = "\n".join(f"updated {path}" for path in changed) or "all models current"
    return CommandResult(payload={"updated": changed}, text=text)


def nodes_command(args: argparse.Namespace) -> CommandResult:
    from vgpn_bt.behaviours.nodes import build_registry

    nodes = []
    lines = []
    for node_type in build_registry():
        ports = [{"name": p.name, "direction": p.direction, "key": p.key,
                  "description": p.description} for p in node_type.ports]
        params = [{"name": p.name, "type": p.type.__name__, "required": p.required,
                   "default": p.default, "description": p.description}
                  for p in node_type.params]
        nodes.append({"tag": node_type.tag, "kind": node_type.kind,
                      "description": node_type.description, "ports": ports, "params": params})
        lines.append(f"{node_type.tag} ({node_type.kind}): {node_type.description}")
        for param in node_type.params:
            default = ("required" if param.required else "optional" if param.default is None
                       else f"default {param.default}")
            lines.append(f"    {param.name}={param.type.__name__} ({default}): "
                         f"{param.description}")
        for port in node_type.ports:
            lines.append(f"    {port.direction} {port.name} {{{port.key}}}: {port.description}")
    return CommandResult(payload={"nodes": nodes}, text="\n".join(lines))
