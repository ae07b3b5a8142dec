"""The ``vgpn`` command: one entry point, one module per command group.

Every module in this package that defines ``register(subparsers)`` adds its subcommands; each
subcommand sets ``handler=`` to a function ``handler(args) -> CommandResult | None``.

The output contract (DESIGN.md §5) lives here and only here:

* ``--json`` on every subcommand prints exactly one JSON object on stdout; logs go to stderr;
* exit 0 on success, 1 when the request was understood but failed (:class:`CommandFailed` or a
  result with ``ok=False``), 2 on bad usage or bad input files (:class:`BadInput`, whose message
  names the file, field or byte offset).

Command modules import heavy libraries (spaCy, torch, pocketsphinx) inside their handlers, so that
``vgpn --help`` and the small commands start fast.
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import pkgutil
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


class BadInput(Exception):
    """Bad usage or a bad input file (exit 2). The message names the file and the problem."""


class CommandFailed(Exception):
    """The request was understood but could not be carried out (exit 1)."""


@dataclass
class CommandResult:
    """What a handler hands back.

    Args:
        payload: the ``--json`` object (names and shapes are the public contract).
        text: the human-readable rendering printed without ``--json``.
        ok: False makes the command exit 1 while still printing ``payload``.
    """

    payload: dict[str, Any] = field(default_factory=dict)
    text: str = ""
    ok: bool = True


Handler = Callable[[argparse.Namespace], CommandResult | None]


def build_parser() -> argparse.ArgumentParser:
    """The full ``vgpn`` argument parser, with every command module registered."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    common.add_argument("-v", "--verbose", action="store_true", help="debug logging on stderr")
    parser = argparse.ArgumentParser(
        prog="vgpn",
        description="Voice-guided pointing robot navigation for a TurtleBot 2 (no ROS).",
        parents=[common],
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    # Each group's parsers inherit --json/--verbose so they work after the subcommand too.
    subparsers.common_parents = [common]  # type: ignore[attr-defined]
    for module_info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{__name__}.{module_info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
    return parser


def add_command(
    subparsers: argparse._SubParsersAction, name: str, *, handler: Handler, help: str
) -> argparse.ArgumentParser:
    """Add one subcommand that accepts the common options.

    Args:
        subparsers: the group's (or the top level's) subparsers object.
        name: the subcommand word.
        handler: called with the parsed arguments.
        help: one line for ``--help``.

    Returns:
        The subcommand's parser, for its own arguments.
    """
    parents = getattr(subparsers, "common_parents", None)
    if parents is None:
        raise TypeError("add_command needs subparsers made by build_parser or add_group")
    sub = subparsers.add_parser(name, help=help, description=help, parents=parents)
    sub.set_defaults(handler=handler)
    return sub


def add_group(
    subparsers: argparse._SubParsersAction, name: str, *, help: str
) -> argparse._SubParsersAction:
    """Add a command group (``vgpn kobuki ...``) and return its subparsers."""
    group = subparsers.add_parser(name, help=help, description=help)
    inner = group.add_subparsers(dest=f"{name}_command", metavar="COMMAND")
    inner.required = True
    inner.common_parents = subparsers.common_parents  # type: ignore[attr-defined]
    return inner


def _emit(result: CommandResult, *, as_json: bool) -> None:
    if as_json:
        json.dump(result.payload, sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    elif result.text:
        sys.stdout.write(result.text.rstrip("\n") + "\n")
    sys.stdout.flush()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``vgpn`` command.

    Args:
        argv: arguments without the program name (default: ``sys.argv[1:]``).

    Returns:
        The exit code (0 ok, 1 failed, 2 bad usage or input).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        stream=sys.stderr,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    # transitions logs every state change at INFO; our machines log the changes that matter.
    logging.getLogger("transitions").setLevel(logging.DEBUG if args.verbose else logging.WARNING)
    try:
        result = args.handler(args)
    except BadInput as error:
        _emit(CommandResult(payload={"error": str(error)}), as_json=args.json)
        print(f"vgpn: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except CommandFailed as error:
        _emit(CommandResult(payload={"error": str(error)}), as_json=args.json)
        print(f"vgpn: {error}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        return EXIT_FAILED
    if result is None:
        return EXIT_OK
    _emit(result, as_json=args.json)
    return EXIT_OK if result.ok else EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
