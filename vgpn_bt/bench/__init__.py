"""The paper's evaluation reproduced in the simulator (issue 9), side by side with pointing-only.

One module per experiment, each with ``run(...) -> dict`` (every number, JSON-ready),
``table(result) -> str`` and ``plot(result, out_dir) -> Path``:

* :mod:`vgpn_bt.bench.table1` - efficiency (the paper's Table I): voice -> navigation goal time,
  T1 speech recognition, T2 pointing estimation, T3 the rest, for both shipped trees;
* :mod:`vgpn_bt.bench.table2` - floor-point accuracy (Table II) under a human pointing-error
  model plus depth and keypoint noise;
* :mod:`vgpn_bt.bench.fig6` - target choice with two objects 20 cm apart (Figure 6);
* :mod:`vgpn_bt.bench.micro` - micro-benchmarks of the parts.

:mod:`vgpn_bt.bench.rig` is the shared runner: the real runtime, tree and devices of
``vgpn sim``, driven try by try and stopped once the navigation goal is issued.
"""

EXPERIMENTS = ("table1", "table2", "fig6", "micro")
