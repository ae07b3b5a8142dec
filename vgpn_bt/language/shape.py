"""The shape string: a dependency tree as one string, the key of the template table.

Each token is written ``KEY__DEP``, followed by its children in brackets in sentence order:
``V__ROOT(to__prep(obj__pobj(det__det,attr__amod)))``. This is the paper's
``POS__DEPREL(children...)`` with spaCy's dependency labels, with two changes that keep the
template table small:

* a word of the command language is keyed by its class rather than its part of speech (``V``
  for every command verb, ``det`` for this/that/the/a, ``obj`` for any object the world knows,
  ``to`` for "to"...), because the tagger's POS for these words varies ("navigate" is tagged
  ADJ, "halt" NOUN); an unknown word is keyed by its Penn tag (``NN``), or ``_`` when it is a
  leaf;
* a run of identical neighbouring siblings is written once, so "the big black chair" and "the
  black chair" share a shape and any number of attributes needs no extra row.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Any

LEAF = "_"

KeyFunction = Callable[[str], "str | None"]


def token_key(token: Any, key_of: KeyFunction) -> str:
    """The key a spaCy token has in a shape string."""
    key = key_of(token.text)
    if key is not None:
        return key
    return (token.tag_ or "X") if token.n_lefts + token.n_rights else LEAF


def token_shape(token: Any, key_of: KeyFunction) -> str:
    """The shape string of the subtree under one spaCy token."""
    label = f"{token_key(token, key_of)}__{token.dep_}"
    children = [shape for shape, _run in child_runs(token, key_of)]
    return f"{label}({','.join(children)})" if children else label


def child_runs(token: Any, key_of: KeyFunction) -> Iterator[tuple[str, list[Any]]]:
    """A token's children grouped into runs of identical shape: (shape, tokens) in order."""
    run: list[Any] = []
    run_shape = None
    for child in token.children:
        shape = token_shape(child, key_of)
        if shape != run_shape and run:
            yield run_shape, run
            run = []
        run_shape = shape
        run.append(child)
    if run:
        yield run_shape, run


def roots(doc: Iterable[Any]) -> list[Any]:
    """The root tokens of a parse, one per sentence spaCy found."""
    return [token for token in doc if token.head.i == token.i]


def doc_shape(doc: Iterable[Any], key_of: KeyFunction) -> str:
    """The shape string of a whole parse (sentences separated by a space)."""
    return " ".join(token_shape(root, key_of) for root in roots(doc))
