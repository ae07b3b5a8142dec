"""Perception: the pose network (torch) -> people with COCO-18 keypoints."""

import os

# OpenMP's default busy-waiting makes 2-thread torch inference 3-5x slower whenever other work
# shares the 2 cores (benchmarks/pose_latency.py); passive waiting does not. libgomp reads this
# once, when torch is first imported, so it is set here, before any torch import of this package.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
