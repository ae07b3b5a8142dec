"""``--world`` / ``--vocabulary``: where the commands that hear or parse words take them from."""

from __future__ import annotations

import argparse

from vgpn_bt.cli import BadInput


def add_vocabulary_options(parser: argparse.ArgumentParser) -> None:
    """Add the mutually exclusive ``--world SEMANTIC_MAP`` and ``--vocabulary FILE`` options."""
    words = parser.add_mutually_exclusive_group()
    words.add_argument(
        "--world", metavar="SEMANTIC_MAP", help="take the object words from a semantic map YAML"
    )
    words.add_argument(
        "--vocabulary",
        metavar="FILE",
        help="take the object words from a YAML file with categories: and attributes: lists",
    )


def vocabulary_from_args(args: argparse.Namespace):
    """The Vocabulary the options name, or None for the default household one.

    Raises:
        BadInput: the semantic map or vocabulary file cannot be read (the message names it).
    """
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
