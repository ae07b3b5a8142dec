"""Stream video modes: what the camera asks a device for and what a recording declares."""

from __future__ import annotations

import re
from dataclasses import dataclass

# OniPixelFormat values (OniCEnums.h, reference §12) by the names users write.
PIXEL_FORMATS: dict[str, int] = {
    "DEPTH_1_MM": 100,
    "DEPTH_100_UM": 101,
    "SHIFT_9_2": 102,
    "SHIFT_9_3": 103,
    "RGB888": 200,
    "YUV422": 201,
    "GRAY8": 202,
    "GRAY16": 203,
    "JPEG": 204,
    "YUYV": 205,
}
PIXEL_FORMAT_NAMES: dict[int, str] = {value: name for name, value in PIXEL_FORMATS.items()}
DEPTH_FORMATS = ("DEPTH_1_MM", "DEPTH_100_UM")
COLOR_FORMATS = ("RGB888",)

_MODE_TEXT = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*@\s*(\d+)\s*(?:\s+([A-Z0-9_]+))?\s*$")


class UnsupportedMode(ValueError):
    """A requested mode the device does not offer; the message lists the ones it does."""


@dataclass(frozen=True)
class VideoMode:
    """One stream mode.

    Args:
        width, height: pixels.
        fps: frames per second.
        pixel_format: a key of :data:`PIXEL_FORMATS` ("DEPTH_1_MM", "RGB888", ...).
    """

    width: int
    height: int
    fps: int
    pixel_format: str

    def __post_init__(self) -> None:
        if self.pixel_format not in PIXEL_FORMATS:
            raise ValueError(
                f"unknown pixel format {self.pixel_format!r}; known: {', '.join(PIXEL_FORMATS)}"
            )
        if self.width <= 0 or self.height <= 0 or self.fps <= 0:
            raise ValueError(f"mode {self} needs positive width, height and fps")

    @classmethod
    def parse(cls, text: str, *, default_format: str) -> VideoMode:
        """Parse ``"640x480@30"`` or ``"640x480@30 DEPTH_100_UM"``.

        Raises:
            ValueError: text not in that form, or an unknown pixel format.
        """
        match = _MODE_TEXT.match(text)
        if match is None:
            raise ValueError(f"mode {text!r} is not WIDTHxHEIGHT@FPS [PIXEL_FORMAT]")
        width, height, fps, pixel_format = match.groups()
        return cls(int(width), int(height), int(fps), pixel_format or default_format)

    @property
    def pixel_format_id(self) -> int:
        """The OniPixelFormat number."""
        return PIXEL_FORMATS[self.pixel_format]

    def __str__(self) -> str:
        return f"{self.width}x{self.height}@{self.fps} {self.pixel_format}"


XTION_DEPTH_MODE = VideoMode(640, 480, 30, "DEPTH_1_MM")
XTION_COLOR_MODE = VideoMode(640, 480, 30, "RGB888")


def choose_mode(requested: VideoMode, supported: list[VideoMode], *, stream: str) -> VideoMode:
    """Return ``requested`` if the device offers it.

    Raises:
        UnsupportedMode: naming the stream and listing every supported mode.
    """
    if requested in supported:
        return requested
    offered = "; ".join(str(mode) for mode in supported) or "none"
    raise UnsupportedMode(
        f"{stream} mode {requested} is not supported; the device offers: {offered}"
    )
