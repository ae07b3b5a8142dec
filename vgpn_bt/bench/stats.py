"""Summary statistics as the paper reports them (mean and sample standard deviation)."""

from __future__ import annotations

import math
from collections.abc import Iterable


def mean_sd(values: Iterable[float], *, digits: int = 2) -> dict[str, float | int | None]:
    """``{"mean", "sd", "n"}`` of ``values`` (sample SD, ddof = 1; None when undefined).

    Args:
        values: the samples (non-finite values are an error: they mean a broken measurement).
        digits: rounding of the mean and SD.

    Raises:
        ValueError: a value is NaN or infinite.
    """
    data = [float(v) for v in values]
    for value in data:
        if not math.isfinite(value):
            raise ValueError(f"non-finite sample {value!r}")
    n = len(data)
    if n == 0:
        return {"mean": None, "sd": None, "n": 0}
    mean = sum(data) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in data) / (n - 1)) if n > 1 else 0.0
    return {"mean": round(mean, digits), "sd": round(sd, digits), "n": n}


def fmt(summary: dict, unit: str = "") -> str:
    """``"12.34 ± 1.23"`` (or ``"-"`` when there is no data)."""
    if summary.get("mean") is None:
        return "-"
    return f"{summary['mean']:.2f} ± {summary['sd']:.2f}{unit}"


def text_table(header: tuple[str, ...], rows: list[tuple]) -> str:
    """A left-aligned plain-text table."""
    lines = [tuple(str(c) for c in header)] + [tuple(str(c) for c in row) for row in rows]
    widths = [max(len(row[i]) for row in lines) for i in range(len(header))]
    out = []
    for k, row in enumerate(lines):
        out.append("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
        if k == 0:
            out.append("  ".join("-" * w for w in widths))
    return "\n".join(out)
