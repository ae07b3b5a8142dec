"""Language understanding: text -> Instruction (dependency parse -> shape -> template)."""

from vgpn_bt.language.instruction import Instruction, InvalidInstruction

__all__ = ["Instruction", "InvalidInstruction"]
