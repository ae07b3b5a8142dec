"""The frame-gap histogram: fixed memory, quantiles at 1 ms resolution, reports that combine."""

from drivers.kobuki.timing import BINS, GapHistogram, combine


def marked(gaps_ms):
    """A histogram of these gaps (mid-bin values: float time stamps are not exact)."""
    histogram = GapHistogram()
    now = 100.0
    histogram.mark(now)
    for gap in gaps_ms:
        now += gap / 1000.0
        histogram.mark(now)
    return histogram


def test_quantiles_and_max():
    report = marked([20.5] * 998 + [150.5, 2500.0]).to_json()
    assert report["n"] == 1000
    assert report["p50_ms"] == 21 and report["p99_ms"] == 21
    assert report["p99.9_ms"] == 151
    assert abs(report["max_ms"] - 2500.0) < 0.01
    assert report["bins"] == {20: 998, 150: 1, BINS: 1}  # beyond 2 s: the overflow bin


def test_a_restart_does_not_count_the_wait():
    histogram = marked([20.5, 20.5])
    histogram.restart()
    histogram.mark(1000.0)  # long after: a reconnection, not a gap
    assert histogram.to_json()["n"] == 2


def test_reports_combine():
    both = combine([marked([20.5] * 10).to_json(), marked([40.5] * 10).to_json()])
    assert both["n"] == 20 and both["p50_ms"] == 21 and both["max_ms"] == 40.5
    assert combine([]) == {"n": 0, "p50_ms": 0.0, "p99_ms": 0.0, "p99.9_ms": 0.0,
                           "max_ms": 0.0, "bins": {}}
