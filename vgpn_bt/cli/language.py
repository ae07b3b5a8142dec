"""``vgpn parse TEXT``: language understanding from the command line (DESIGN.md §5)."""

from __future__ import annotations

import argparse

from vgpn_bt.cli import BadInput, CommandResult, add_command


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``vgpn parse``."""
    parse = add_command(
        subparsers,
        "parse",
        handler=parse_command,
        help="parse a spoken or typed command into an instruction",
    )
    parse.add_argument("text", nargs="+", help="the command (several words may be given)")
    words = parse.add_mutually_exclusive_group()
    words.add_argument(
        "--world", metavar="SEMANTIC_MAP", help="take the object words from a semantic map YAML"
    )
    words.add_argument(
        "--vocabulary",
        metavar="FILE",
        help="take the object words from a YAML file with categories: and attributes: lists",
    )


def parse_command(args: argparse.Namespace) -> CommandResult:
    """Parse ``args.text``; exit 1 when it is not understood.

    Raises:
        BadInput: the semantic map or vocabulary file cannot be read.
    """
    from vgpn_bt.language.parser import CommandParser

    parser = CommandParser(vocabulary=_vocabulary(args))
    result = parser.parse(" ".join(args.text))
    if result.ok:
        text = f"{result.canonical}\n  shape: {result.shape}\n  template: {result.template}"
    else:
        text = f"not understood: {result.error}"
    return CommandResult(payload=result.to_json(), text=text, ok=result.ok)


def _vocabulary(args: argparse.Namespace):
    from vgpn_bt.language.vocabulary import Vocabulary, VocabularyError

    if args.vocabulary:
        try:
            return Vocabulary.load(args.vocabulary)
        except VocabularyError as error:
            raise BadInput(str(error)) from error
    if args.world:
        from vgpn_bt.world.semantic_map import load_semantic_map

        try:
            return load_semantic_map(args.world).vocabulary()
        except Exception as error:  # SemanticMapError and unreadable files alike
            raise BadInput(f"{args.world}: {error}") from error
    return None
