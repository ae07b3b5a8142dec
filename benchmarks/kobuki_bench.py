"""Kobuki driver micro-benchmarks (issue 2): parser throughput, driver CPU, command latency.

Run: ``.venv/bin/python benchmarks/kobuki_bench.py [--json] [--cpu-seconds 30] [--only NAME]``

* ``parser``: a 10 MB stream of standard 81-byte feedback frames (changing values) with 1 % of
  its bytes random garbage inserted between frames, fed in 4096-byte chunks; MB/s of wall time
  and of process CPU time (best of 3), and whether every frame was recovered. Target >= 5 MB/s.
* ``cpu``: the fake firmware runs in a *separate process* (its CPU is not counted); the driver
  reads its 50 Hz stream for N seconds while the main thread commands a velocity at 10 Hz;
  CPU seconds of this process (all driver threads) / wall seconds. Target <= 2 % of one core.
* ``latency``: set_velocity() -> the base-control bytes read by the fake in its own process
  (CLOCK_MONOTONIC is system-wide); 500 distinct commands at random phases of the frame cycle;
  median and p99. Target p99 <= 2 ms. Also the duration of the set_velocity() call, which
  returns after the write: the difference is the kernel and the reading process's wake-up.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from drivers.kobuki.driver import KobukiDriver  # noqa: E402
from drivers.kobuki.feedback import (  # noqa: E402
    BasicSensorData,
    CliffADC,
    DockingIR,
    GeneralPurposeInput,
    Inertia,
    MotorCurrent,
    ThreeAxisGyro,
)
from drivers.kobuki.packet_finder import PacketFinder  # noqa: E402
from drivers.kobuki.protocol import build_frame  # noqa: E402


def make_stream(*, size: int, garbage_fraction: float, seed: int = 7) -> tuple[bytes, int]:
    """(stream, number of frames) of standard feedback frames with garbage between them."""
    rng = random.Random(seed)
    out = bytearray()
    frames = 0
    garbage = 0
    while len(out) < size:
        k = frames
        records = (
            BasicSensorData(
                k & 0xFFFF, 0, 0, 0, (3 * k) & 0xFFFF, (5 * k) & 0xFFFF, 10, -10, 0, 0, 160, 0
            ),  # fmt: skip
            DockingIR(0, 0, 0),
            Inertia((k % 36000) - 18000, 150),
            CliffADC(2400, 2400, 2400),
            MotorCurrent(3, 3),
            ThreeAxisGyro(k & 0xFF, ((1, -2, k % 100), (2, -1, k % 100))),
            GeneralPurposeInput(0, (0, 0, 0, 0)),
        )
        out += build_frame(b"".join(record.encode() for record in records))
        frames += 1
        while garbage < garbage_fraction * len(out):
            burst = rng.randbytes(rng.randint(1, 16))
            out += burst
            garbage += len(burst)
    return bytes(out), frames


def bench_parser() -> dict:
    stream, expected = make_stream(size=10_000_000, garbage_fraction=0.01)
    best_wall = best_cpu = float("inf")
    recovered = 0
    for _ in range(3):
        finder = PacketFinder()
        wall, cpu = time.perf_counter(), time.process_time()
        recovered = 0
        for start in range(0, len(stream), 4096):
            recovered += len(finder.feed(stream[start : start + 4096]))
        recovered += len(finder.flush())
        best_wall = min(best_wall, time.perf_counter() - wall)
        best_cpu = min(best_cpu, time.process_time() - cpu)
    megabytes = len(stream) / 1e6
    return {
        "stream_mb": round(megabytes, 2),
        "frames": expected,
        "frames_recovered": recovered,
        "checksum_errors": finder.stats.checksum_errors,
        "bytes_discarded": finder.stats.bytes_discarded,
        "mb_per_s_wall": round(megabytes / best_wall, 2),
        "mb_per_s_cpu": round(megabytes / best_cpu, 2),
        "target_mb_per_s": 5.0,
    }


class FakeProcess:
    """``python -m drivers.kobuki.fake_firmware`` in its own process."""

    def __init__(self, *, log_commands: bool = False) -> None:
        command = [sys.executable, "-m", "drivers.kobuki.fake_firmware"]
        if log_commands:
            command.append("--log-commands")
        self.process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, text=True)
        self.port = self.process.stdout.readline().strip()
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.process.stdout:
            self.lines.append(line)

    def stop(self) -> None:
        self.process.terminate()
        self.process.wait(timeout=5)


def thread_cpu_seconds(native_id: int) -> float:
    """utime + stime of one thread of this process, from /proc (clock ticks -> s)."""
    fields = Path(f"/proc/self/task/{native_id}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def bench_cpu(seconds: float) -> dict:
    fake = FakeProcess()
    try:
        with KobukiDriver(fake.port) as driver:
            driver.wait_until_streaming(timeout=5.0)
            reader = driver._thread.native_id
            frames_before = driver.snapshot().stats.frames
            wall, cpu = time.perf_counter(), time.process_time()
            reader_cpu = thread_cpu_seconds(reader)
            end = wall + seconds
            while time.perf_counter() < end:
                driver.set_velocity(0.2, 0.1)  # a navigation controller's 10 Hz
                time.sleep(0.1)
            reader_cpu = thread_cpu_seconds(reader) - reader_cpu
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            frames = driver.snapshot().stats.frames - frames_before
    finally:
        fake.stop()
    return {
        "seconds": round(wall, 2),
        "frames": frames,
        "frame_rate_hz": round(frames / wall, 1),
        "cpu_percent_of_one_core": round(100.0 * cpu / wall, 2),
        "reader_thread_percent": round(100.0 * reader_cpu / wall, 2),
        "cpu_us_per_frame": round(1e6 * cpu / max(frames, 1), 1),
        "target_percent": 2.0,
    }


def bench_latency(samples: int = 500) -> dict:
    fake = FakeProcess(log_commands=True)
    rng = random.Random(3)
    sent: list[tuple[float, int]] = []
    calls: list[float] = []
    try:
        with KobukiDriver(fake.port, watchdog_s=5.0) as driver:
            driver.wait_until_streaming(timeout=5.0)
            for k in range(samples):
                speed = 100 + (k % 400)  # distinct from its neighbours
                time.sleep(rng.uniform(0.004, 0.016))
                called = time.monotonic()
                sent.append((called, speed))
                driver.set_velocity(speed / 1000.0, 0.0)  # returns once the bytes are written
                calls.append((time.monotonic() - called) * 1000.0)
            time.sleep(0.3)
            driver.set_velocity(0.0, 0.0)
    finally:
        fake.stop()
    arrivals: dict[int, list[float]] = {}
    for line in fake.lines:
        stamp, speed, _radius = line.split()
        arrivals.setdefault(int(speed), []).append(float(stamp))
    latencies = []
    for stamp, speed in sent:
        later = [arrival for arrival in arrivals.get(speed, ()) if arrival >= stamp]
        if later:
            latencies.append((min(later) - stamp) * 1000.0)
    latencies.sort()
    calls.sort()
    return {
        "call_median_ms": round(statistics.median(calls), 3),
        "call_p99_ms": round(calls[int(0.99 * (len(calls) - 1))], 3),
        "samples": len(latencies),
        "median_ms": round(statistics.median(latencies), 3),
        "p99_ms": round(latencies[int(0.99 * (len(latencies) - 1))], 3),
        "max_ms": round(latencies[-1], 3),
        "target_p99_ms": 2.0,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--cpu-seconds", type=float, default=30.0)
    parser.add_argument("--only", choices=("parser", "cpu", "latency"))
    args = parser.parse_args(argv)
    results: dict[str, dict] = {}
    if args.only in (None, "parser"):
        results["parser"] = bench_parser()
    if args.only in (None, "cpu"):
        results["cpu"] = bench_cpu(args.cpu_seconds)
    if args.only in (None, "latency"):
        results["latency"] = bench_latency()
    results["machine"] = {"cpus": os.cpu_count(), "load_average_1min": os.getloadavg()[0]}
    if args.json:
        print(json.dumps(results))
        return 0
    rows = []
    if "parser" in results:
        r = results["parser"]
        rows.append(("parser throughput (10 MB, 1 % garbage)",
                     f"{r['mb_per_s_wall']} MB/s wall, {r['mb_per_s_cpu']} MB/s CPU; "
                     f"{r['frames_recovered']}/{r['frames']} frames", ">= 5 MB/s"))  # fmt: skip
    if "cpu" in results:
        r = results["cpu"]
        rows.append((f"driver CPU at {r['frame_rate_hz']} Hz over {r['seconds']} s",
                     f"{r['cpu_percent_of_one_core']} % of one core (reader thread "
                     f"{r['reader_thread_percent']} %, {r['cpu_us_per_frame']} us/frame)",
                     "<= 2 %"))  # fmt: skip
    if "latency" in results:
        r = results["latency"]
        rows.append(("set_velocity -> bytes on the pty",
                     f"median {r['median_ms']} ms, p99 {r['p99_ms']} ms (n={r['samples']}); "
                     f"the set_velocity call itself: median {r['call_median_ms']} ms, "
                     f"p99 {r['call_p99_ms']} ms",
                     "p99 <= 2 ms"))  # fmt: skip
    width = max(len(row[0]) for row in rows)
    print(f"{'benchmark':<{width}} | result | target")
    for name, value, target in rows:
        print(f"{name:<{width}} | {value} | {target}")
    print(f"(machine: {os.cpu_count()} CPUs, 1-min load average "
          f"{results['machine']['load_average_1min']:.2f})")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
