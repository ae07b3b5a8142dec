"""Asus Xtion Pro Live through OpenNI2, with .oni recordings as its hardware-free twin.

The OpenNI2 parts (:mod:`drivers.xtion.camera`, :mod:`drivers.xtion.library`) import the
``openni`` bindings only when a camera is opened.
"""

from drivers.xtion.frame import Intrinsics, RgbdFrame
from drivers.xtion.modes import XTION_COLOR_MODE, XTION_DEPTH_MODE, UnsupportedMode, VideoMode

__all__ = [
    "XTION_COLOR_MODE",
    "XTION_DEPTH_MODE",
    "Intrinsics",
    "RgbdFrame",
    "UnsupportedMode",
    "VideoMode",
]
