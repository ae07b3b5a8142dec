"""Asus Xtion Pro Live through OpenNI2, with .oni recordings as its hardware-free twin."""

from drivers.xtion.frame import Intrinsics, RgbdFrame

__all__ = ["Intrinsics", "RgbdFrame"]
