"""How regularly the driver handles frames: a fixed-size histogram of the gaps between them.

The base streams every 20 ms; a gap much longer than that is time in which the driver heard
nothing (a silent link) or could not listen (a starved reader). Fixed 1 ms bins up to 2 s plus
one overflow bin: constant memory however long the robot runs.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable

BIN_MS = 1
BINS = 2000
_QUANTILES = (("p50_ms", 0.5), ("p99_ms", 0.99), ("p99.9_ms", 0.999))


class GapHistogram:
    """Gaps between consecutive events, binned at 1 ms; thread-safe."""

    def __init__(self) -> None:
        self._counts = [0] * (BINS + 1)
        self._max_ms = 0.0
        self._last: float | None = None
        self._lock = threading.Lock()

    def mark(self, now: float) -> None:
        """An event at monotonic time ``now`` (s): records the gap since the previous one."""
        with self._lock:
            if self._last is not None:
                gap_ms = max(0.0, now - self._last) * 1000.0
                self._counts[min(int(gap_ms / BIN_MS), BINS)] += 1
                self._max_ms = max(self._max_ms, gap_ms)
            self._last = now

    def restart(self) -> None:
        """Forget the previous event (after a reconnection the wait was not the reader's)."""
        with self._lock:
            self._last = None

    def to_json(self) -> dict:
        """``{"n", "p50_ms", "p99_ms", "p99.9_ms", "max_ms", "bins"}``; quantiles are upper bin
        edges, ``bins`` maps a bin's lower edge (ms) to its count (non-empty bins only)."""
        with self._lock:
            bins = {index * BIN_MS: count for index, count in enumerate(self._counts) if count}
            return summarise(bins, self._max_ms)


def summarise(bins: dict[int, int], max_ms: float) -> dict:
    """The report of a histogram given as ``{lower edge ms: count}``."""
    total = sum(bins.values())
    report: dict = {"n": total}
    ordered = sorted(bins.items())
    for name, q in _QUANTILES:
        report[name] = _quantile(ordered, total, q, max_ms)
    report["max_ms"] = round(max_ms, 2)
    report["bins"] = dict(ordered)
    return report


def combine(reports: Iterable[dict]) -> dict:
    """One report of several (e.g. one driver per scenario)."""
    bins: dict[int, int] = {}
    max_ms = 0.0
    for report in reports:
        for edge, count in report["bins"].items():
            bins[int(edge)] = bins.get(int(edge), 0) + count
        max_ms = max(max_ms, report["max_ms"])
    return summarise(bins, max_ms)


def _quantile(ordered: list[tuple[int, int]], total: int, q: float, max_ms: float) -> float:
    seen = 0
    for edge, count in ordered:
        seen += count
        if seen >= q * total:
            return round(min(edge + BIN_MS, max_ms), 2)
    return round(max_ms, 2)
