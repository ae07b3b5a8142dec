"""Language understanding: text -> Instruction (dependency parse -> shape -> template)."""

from vgpn_bt.language.instruction import Instruction, InvalidInstruction
from vgpn_bt.language.vocabulary import Vocabulary

__all__ = ["Instruction", "InvalidInstruction", "Vocabulary"]
