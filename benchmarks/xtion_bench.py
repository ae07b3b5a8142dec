""".oni write/read throughput per codec at 640×480, and the latency of one on-demand RGB-D grab.

Run: ``.venv/bin/python benchmarks/xtion_bench.py [--frames N] [--json]``

* write: OniWriter frames/s (encode + write), one frame = a depth and a colour image;
* read: OpenNI2Camera pairs/s through the real libOpenNI2 (file URI, manual speed, repeat off);
* grab: the time for ``grab()`` to return one fresh pair on demand from playback (median, p95);
* size: bytes per frame on disk.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from drivers.xtion.camera import EndOfRecording, OpenNI2Camera  # noqa: E402
from drivers.xtion.frame import Intrinsics, RgbdFrame  # noqa: E402
from drivers.xtion.oni_writer import OniWriter  # noqa: E402

CODECS = [
    ("16zT", "NONE"),
    ("16zP", "NONE"),
    ("NONE", "NONE"),
    ("16zT", "JPEG"),
    ("NONE", "JPEG"),
]


def scene(count: int, *, width: int = 640, height: int = 480) -> list[RgbdFrame]:
    """Room-like frames: a floor ramp, a moving box, sensor noise, holes, textured colour."""
    rng = np.random.default_rng(7)
    rows, cols = np.mgrid[0:height, 0:width]
    intrinsics = Intrinsics.from_fov(width=width, height=height)
    frames = []
    for k in range(count):
        depth = 900 + rows * 8 + cols // 9 + rng.integers(-4, 5, (height, width))
        x0 = (37 * k) % (width // 2)
        depth[height // 3 : 2 * height // 3, x0 : x0 + width // 5] = 1500
        depth[rng.random((height, width)) < 0.04] = 0
        depth[:, :8] = 0
        rgb = np.stack(((cols // 3) % 256, (rows // 2) % 256, (cols + rows + 5 * k) % 256), -1)
        rgb = (rgb + rng.integers(0, 12, rgb.shape)).astype(np.uint8)
        frames.append(
            RgbdFrame(
                rgb=rgb,
                depth_mm=np.clip(depth, 0, 10_000).astype(np.uint16),
                intrinsics=intrinsics,
                timestamp_us=k * 33_333,
                frame_index=k + 1,
                color_timestamp_us=k * 33_333,
                color_frame_index=k + 1,
            )
        )
    return frames


def bench_codec(frames: list[RgbdFrame], depth_codec: str, color_codec: str, folder: Path) -> dict:
    path = folder / f"bench_{depth_codec}_{color_codec}.oni"
    started = time.perf_counter()
    with OniWriter(path, depth_codec=depth_codec, color_codec=color_codec) as writer:
        for frame in frames:
            writer.write_frame(frame)
    write_s = time.perf_counter() - started

    grabs = []
    with OpenNI2Camera(path) as camera:
        started = time.perf_counter()
        while True:
            before = time.perf_counter()
            try:
                camera.grab(timeout_s=5.0)
            except EndOfRecording:
                break
            grabs.append(time.perf_counter() - before)
        read_s = time.perf_counter() - started
    if len(grabs) != len(frames):
        raise RuntimeError(f"{path}: played {len(grabs)} of {len(frames)} frames")
    grabs_ms = sorted(1000 * g for g in grabs)
    return {
        "depth_codec": depth_codec,
        "color_codec": color_codec,
        "frames": len(frames),
        "write_fps": len(frames) / write_s,
        "read_fps": len(frames) / read_s,
        "grab_ms_median": statistics.median(grabs_ms),
        "grab_ms_p95": grabs_ms[int(0.95 * (len(grabs_ms) - 1))],
        "bytes_per_frame": path.stat().st_size / len(frames),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60, help="frames per codec (default 60)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    frames = scene(args.frames)
    with tempfile.TemporaryDirectory() as tmp:
        rows = [bench_codec(frames, d, c, Path(tmp)) for d, c in CODECS]
    raw = 640 * 480 * 5
    if args.json:
        print(json.dumps({"resolution": "640x480", "raw_bytes_per_frame": raw, "codecs": rows}))
        return 0
    print(f".oni at 640x480, {args.frames} frames per codec (raw frame {raw / 1e6:.2f} MB)")
    header = f"{'depth':>5} {'colour':>6} {'write f/s':>10} {'read f/s':>9} "
    header += f"{'grab ms (med / p95)':>20} {'MB/frame':>9}"
    print(header)
    for r in rows:
        print(
            f"{r['depth_codec']:>5} {r['color_codec']:>6} {r['write_fps']:>10.1f} "
            f"{r['read_fps']:>9.1f} {r['grab_ms_median']:>10.2f} / {r['grab_ms_p95']:<7.2f} "
            f"{r['bytes_per_frame'] / 1e6:>9.3f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
