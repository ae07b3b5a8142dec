"""Pairing depth and colour frames by device timestamp.

Depth and colour arrive as separate streams, not necessarily at the same rate or in step (the
Dummy device sends colour at half the depth rate). The pairer keeps the last few unpaired frames
of each stream and pairs a new frame with the closest one of the other stream within a tolerance.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StreamFrame:
    """One frame of one stream, copied out of OpenNI2's buffer.

    Args:
        image: depth (H×W uint16) or colour (H×W×3 uint8).
        timestamp_us: device timestamp.
        frame_index: the stream's frame number.
    """

    image: np.ndarray
    timestamp_us: int
    frame_index: int


class FramePairer:
    """Pairs depth with colour frames whose timestamps differ by at most ``tolerance_us``.

    Args:
        tolerance_us: the largest accepted |t_depth - t_colour|.
        history: unpaired frames kept per stream.
    """

    def __init__(self, *, tolerance_us: int, history: int = 4) -> None:
        self.tolerance_us = int(tolerance_us)
        self._depth: deque[StreamFrame] = deque(maxlen=history)
        self._color: deque[StreamFrame] = deque(maxlen=history)

    def add_depth(self, frame: StreamFrame) -> tuple[StreamFrame, StreamFrame] | None:
        """Offer a depth frame; returns (depth, colour) when it completes a pair."""
        color = self._match(frame, self._color)
        if color is None:
            self._depth.append(frame)
            return None
        return frame, color

    def add_color(self, frame: StreamFrame) -> tuple[StreamFrame, StreamFrame] | None:
        """Offer a colour frame; returns (depth, colour) when it completes a pair."""
        depth = self._match(frame, self._depth)
        if depth is None:
            self._color.append(frame)
            return None
        return depth, frame

    def clear(self) -> None:
        """Forget every unpaired frame."""
        self._depth.clear()
        self._color.clear()

    def _match(self, frame: StreamFrame, others: deque[StreamFrame]) -> StreamFrame | None:
        best = None
        for other in others:
            gap = abs(other.timestamp_us - frame.timestamp_us)
            if gap <= self.tolerance_us and (
                best is None or gap < abs(best.timestamp_us - frame.timestamp_us)
            ):
                best = other
        if best is None:
            return None
        # Frames older than the match can no longer pair with anything newer: drop them too.
        while others and others[0] is not best:
            others.popleft()
        others.popleft()
        return best
