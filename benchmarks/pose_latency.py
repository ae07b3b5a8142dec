"""CPU latency of the pose estimator per 640×480 frame: network and PAF grouping apart.

Frames: scikit-image's astronaut (one person) and two mirrored copies side by side (two people),
letter-boxed into 640×480. Each network input size is run ``--runs`` times after a warm-up; the
table gives medians (and the 90th percentile and minimum of the total) in milliseconds. On a
shared 2-core machine the minimum is the best estimate of the uncontended cost; the 1-minute
load average is printed with the table.

    .venv/bin/python benchmarks/pose_latency.py [--json] [--runs 15] [--threads 2]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys

import cv2
import numpy as np
from skimage import data

from vgpn_bt.perception.estimator import OpenPoseEstimator
from vgpn_bt.perception.models import fetch_model

NET_SIZES = ((256, 192), (320, 240), (368, 276), (432, 324))


def frames() -> dict[str, np.ndarray]:
    photo = data.astronaut()
    one = np.full((480, 640, 3), 128, np.uint8)
    one[:, 80:560] = cv2.resize(photo, (480, 480), interpolation=cv2.INTER_AREA)
    pair = np.full((480, 640, 3), 128, np.uint8)
    both = np.concatenate([photo, photo[:, ::-1]], axis=1)
    pair[80:400] = cv2.resize(both, (640, 320), interpolation=cv2.INTER_AREA)
    return {"1 person": one, "2 people": pair}


def measure(estimator: OpenPoseEstimator, frame: np.ndarray, runs: int) -> dict:
    estimator.estimate(frame)  # warm-up: first call allocates
    network, grouping, total, found = [], [], [], 0
    for _ in range(runs):
        found = len(estimator.estimate(frame))
        network.append(estimator.timings.network_ms)
        grouping.append(estimator.timings.grouping_ms)
        total.append(estimator.timings.total_ms)
    total.sort()
    return {
        "network_ms": statistics.median(network),
        "grouping_ms": statistics.median(grouping),
        "total_ms": statistics.median(total),
        "total_min_ms": total[0],
        "total_p90_ms": total[min(len(total) - 1, int(0.9 * len(total)))],
        "people": found,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--runs", type=int, default=15)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args(argv)
    model = fetch_model(progress=lambda line: print(line, file=sys.stderr))
    rows = []
    for net_size in NET_SIZES:
        estimator = OpenPoseEstimator(model.path, net_size=net_size, threads=args.threads)
        for name, frame in frames().items():
            rows.append({"net_size": f"{net_size[0]}x{net_size[1]}", "frame": name,
                         **measure(estimator, frame, args.runs)})  # fmt: skip
    result = {
        "frame": "640x480",
        "threads": args.threads,
        "runs": args.runs,
        "load_average_1min": os.getloadavg()[0],
        "rows": rows,
    }
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"pose latency per 640x480 frame, {args.threads} threads, median of {args.runs} runs "
          f"(load average {result['load_average_1min']:.1f})")  # fmt: skip
    print(f"{'net input':>10} {'frame':>9} {'network':>9} {'grouping':>9} {'total':>8} "
          f"{'p90':>8} {'min':>8} {'people':>6}")  # fmt: skip
    for row in rows:
        print(f"{row['net_size']:>10} {row['frame']:>9} {row['network_ms']:>7.1f}ms "
              f"{row['grouping_ms']:>7.1f}ms {row['total_ms']:>6.1f}ms "
              f"{row['total_p90_ms']:>6.1f}ms {row['total_min_ms']:>6.1f}ms "
              f"{row['people']:>6}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
