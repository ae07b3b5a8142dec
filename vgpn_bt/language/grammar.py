"""The second, independent path: a small LALR grammar of the command language (lark).

It reads the normalised words directly, with no statistical model, so it disagrees with the
template path only where spaCy's tree is odd. Words are classed by the same lexicon and
vocabulary; a word neither knows is a ``WORD``, so that "go to that giraffe" still parses and the
slot check can name the word it does not know.
"""

from __future__ import annotations

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedInput
from lark.lexer import Lexer

from vgpn_bt.language.errors import NotUnderstood
from vgpn_bt.language.lexicon import (
    ATTRIBUTE,
    DET,
    LINEAR,
    NUMBER,
    OBJECT,
    PLACE,
    ROTATION,
    UNIT,
    VERB,
)
from vgpn_bt.language.slots import Frame
from vgpn_bt.language.words import CommandWords, spoken

GRAMMAR = r"""
start: goto_object | goto_place | move | turn | undirected | stop

goto_object: VERB TO noun_phrase place?
goto_place: VERB place
place: OVER? PLACE
noun_phrase: DET? modifier* head
modifier: ATTR | WORD
head: OBJ | WORD

move: VERB LIN amount? | VERB amount LIN
turn: VERB ROT amount? | VERB amount ROT
amount: BY? NUM UNIT?
undirected: VERB amount

stop: VERB

%declare VERB TO BY OVER DET PLACE LIN ROT NUM UNIT OBJ ATTR WORD
"""

# Shape-string key -> grammar terminal; words with no key are WORD.
_TERMINALS = {
    VERB: "VERB",
    DET: "DET",
    PLACE: "PLACE",
    LINEAR: "LIN",
    ROTATION: "ROT",
    NUMBER: "NUM",
    UNIT: "UNIT",
    OBJECT: "OBJ",
    ATTRIBUTE: "ATTR",
    "to": "TO",
    "by": "BY",
    "over": "OVER",
}
_RULE_ACTIONS = {
    "goto_object": "goto",
    "goto_place": "goto",
    "move": "move",
    "turn": "turn",
    "stop": "stop",
}  # "undirected" takes its action from the verb or unit (see CommandGrammar)
_TERMINAL_SLOTS = {
    "VERB": "verb",
    "DET": "determiner",
    "PLACE": "place",
    "LIN": "direction",
    "ROT": "direction",
    "NUM": "amount",
    "UNIT": "unit",
}


class _ClassedWords(Lexer):
    """Lark lexer over already classed words: the input is a list of (terminal, word)."""

    def __init__(self, lexer_conf) -> None:
        pass

    def lex(self, data):
        for index, (terminal, word) in enumerate(data):
            yield Token(terminal, word, start_pos=index)


class CommandGrammar:
    """Parses normalised words into a :class:`Frame` with the command grammar.

    Args:
        words: the lexicon and vocabulary that class the words.
    """

    def __init__(self, *, words: CommandWords) -> None:
        self._words = words
        self._parser = Lark(GRAMMAR, parser="lalr", lexer=_ClassedWords)

    def frame(self, words: list[str]) -> Frame:
        """The frame of one command.

        Raises:
            NotUnderstood: the words are not a sentence of the grammar; the reason names where.
        """
        classed = [(_TERMINALS.get(self._words.key(word) or "", "WORD"), word) for word in words]
        try:
            tree = self._parser.parse(classed)
        except UnexpectedInput as error:
            raise NotUnderstood(_explain(error, words)) from None
        command = tree.children[0]
        frame = Frame(action=_RULE_ACTIONS.get(command.data, "move"))
        self._collect(frame, command)
        if command.data == "undirected":
            frame.action = self._undirected_action(frame)
        return frame

    def _undirected_action(self, frame: Frame) -> str:
        """ "turn 90 degrees", "move 2 meters": read as the action the verb or unit implies, so
        that the slot check can say which way is missing."""
        lexicon = self._words.lexicon
        actions = lexicon.verbs.get(frame.verb or "", frozenset())
        unit = lexicon.units.get(frame.unit or "", (None, 1.0))[0]
        if "turn" in actions or unit == "degree":
            return "turn"
        return "move"

    def _collect(self, frame: Frame, tree: Tree) -> None:
        for child in tree.children:
            if isinstance(child, Tree):
                if child.data == "noun_phrase":
                    self._noun_phrase(frame, child)
                else:
                    self._collect(frame, child)
            elif child.type in _TERMINAL_SLOTS:
                frame.put(_TERMINAL_SLOTS[child.type], str(child))

    def _noun_phrase(self, frame: Frame, tree: Tree) -> None:
        for child in tree.children:
            if isinstance(child, Token):
                frame.put("determiner", str(child))
            elif child.data == "modifier":
                frame.put("attributes", str(child.children[0]))
            else:
                frame.put("object", str(child.children[0]))


def _explain(error: UnexpectedInput, words: list[str]) -> str:
    """Where the words leave the grammar, in words."""
    position = getattr(error, "pos_in_stream", None)
    token = getattr(error, "token", None)
    if token is None or token.type == "$END" or position is None or position >= len(words):
        return f"incomplete command: {' '.join(words)!r} ends too early"
    before = " ".join(words[:position])
    if not before:
        return f"not a command: {words[position]!r} is not an action I know"
    return f"unexpected {spoken(words[position])!r} after {spoken(before)!r}"
