"""``vgpn kobuki ...``: decode captured bytes, run the fake base, watch a base, the square demo."""

from __future__ import annotations

import argparse
import json
import logging
import math
import re
import sys
import time

from vgpn_bt.cli import BadInput, CommandFailed, CommandResult, add_command, add_group

log = logging.getLogger(__name__)


def register(subparsers) -> None:
    group = add_group(subparsers, "kobuki", help="Kobuki base tools (serial protocol, fake base)")
    decode = add_command(
        group, "decode", handler=decode_command, help="decode a captured Kobuki byte stream"
    )
    decode.add_argument("hex", nargs="+", metavar="HEX", help="bytes in hex (spaces allowed)")
    sim = add_command(group, "sim", handler=sim_command, help="run the fake Kobuki on a pty")
    sim.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    sim.add_argument("--firmware", default="1.2.0", help="firmware version it reports (X.Y.Z)")
    sim.add_argument("--slip", type=float, default=0.0, help="wheel slip fraction, 0..0.9")
    monitor = add_command(
        group, "monitor", handler=monitor_command, help="watch a base: state, events, pose"
    )
    monitor.add_argument("port", metavar="PORT", help="serial port or pyserial URL")
    monitor.add_argument("--duration", type=float, default=None, help="stop after N seconds")
    monitor.add_argument("--period", type=float, default=1.0, help="pose print period (s)")
    demo = add_command(
        group, "demo", handler=demo_command,
        help="fake base + real driver through a pty: drive a 1 m square on odometry",
    )  # fmt: skip
    demo.add_argument("--side", type=float, default=1.0, help="side length (m)")
    demo.add_argument("--speed", type=float, default=0.3, help="cruise speed (m/s)")


def _quiet_transitions() -> None:
    # transitions logs every state change at INFO; our driver logs the ones that matter.
    logging.getLogger("transitions").setLevel(logging.WARNING)


def parse_hex(arguments: list[str]) -> bytes:
    """Join HEX arguments into bytes; spaces, ``:`` and ``0x`` prefixes are allowed.

    Raises:
        BadInput: naming the argument and character offset of the first bad digit.
    """
    out = bytearray()
    for index, argument in enumerate(arguments, start=1):
        text = re.sub(r"0[xX](?=[0-9a-fA-F])", "", argument)
        cleaned = re.sub(r"[\s:,]", "", text)
        bad = re.search(r"[^0-9a-fA-F]", cleaned)
        if bad:
            raise BadInput(
                f"HEX argument {index} ({argument!r}): {bad.group()!r} at character "
                f"{text.find(bad.group()) + 1} is not a hex digit"
            )
        if len(cleaned) % 2:
            raise BadInput(
                f"HEX argument {index} ({argument!r}) has an odd number of hex digits "
                f"({len(cleaned)}): each byte needs two"
            )
        out += bytes.fromhex(cleaned)
    return bytes(out)


def decode_command(args: argparse.Namespace) -> CommandResult:
    from drivers.kobuki.packet_finder import PacketFinder

    data = parse_hex(args.hex)
    finder = PacketFinder()
    frames = finder.feed(data) + finder.flush()
    stats = finder.stats
    payload = {
        "frames": [frame.to_json() for frame in frames],
        "stats": {
            "frames": stats.frames,
            "checksum_errors": stats.checksum_errors,
            "bytes_discarded": stats.bytes_discarded,
            "unknown": stats.unknown,
            "malformed": stats.malformed,
            "bytes": len(data),
        },
    }
    lines = [f"{len(data)} bytes: {stats.frames} frames, {stats.checksum_errors} bad checksums, "
             f"{stats.bytes_discarded} bytes discarded"]  # fmt: skip
    for number, frame in enumerate(payload["frames"]):
        lines.append(f"frame {number}:")
        lines += [f"  {key}: {json.dumps(fields)}" for key, fields in frame.items()]
    return CommandResult(payload=payload, text="\n".join(lines))


def sim_command(args: argparse.Namespace) -> CommandResult:
    from drivers.kobuki.fake_firmware import FakeKobuki

    if not re.fullmatch(r"\d{1,3}\.\d{1,3}\.\d{1,3}", args.firmware):
        raise BadInput(f"--firmware {args.firmware!r}: expected MAJOR.MINOR.PATCH, e.g. 1.2.0")
    if not 0.0 <= args.slip <= 0.9:
        raise BadInput(f"--slip {args.slip}: expected a fraction 0..0.9")
    firmware = tuple(int(part) for part in args.firmware.split("."))
    if max(firmware) > 255:
        raise BadInput(f"--firmware {args.firmware!r}: each part must be 0..255")
    fake = FakeKobuki(firmware_version=firmware, slip=args.slip).start()
    try:
        if args.json:
            print(json.dumps({"port": fake.port, "pty": fake.slave_name}), flush=True)
        else:
            print(f"fake Kobuki streaming on {fake.port} (-> {fake.slave_name}); Ctrl-C stops",
                  flush=True)  # fmt: skip
        end = None if args.duration is None else time.monotonic() + args.duration
        while end is None or time.monotonic() < end:
            time.sleep(0.1)
        x, y, theta = fake.true_pose
    except KeyboardInterrupt:
        x, y, theta = fake.true_pose
    finally:
        fake.stop()
    print(f"stopped; true pose x={x:.3f} m y={y:.3f} m theta={math.degrees(theta):.1f} deg",
          file=sys.stderr)  # fmt: skip
    return None


def _start_driver(port: str, *, listener=None):
    from drivers.kobuki.driver import KobukiDriver
    from drivers.kobuki.errors import KobukiError, PortNotFound, PortPermissionDenied

    driver = KobukiDriver(port)
    if listener is not None:
        driver.add_listener(listener)
    try:
        driver.start()
    except (PortNotFound, PortPermissionDenied) as error:
        raise BadInput(str(error)) from error
    except KobukiError as error:
        raise CommandFailed(str(error)) from error
    return driver


def _event_json(event) -> dict:
    fields = {key: (value.value if hasattr(value, "value") else value)
              for key, value in event.__dict__.items()}  # fmt: skip
    return {"event": type(event).__name__, **fields}


def monitor_command(args: argparse.Namespace) -> CommandResult:
    from drivers.kobuki.errors import KobukiError

    _quiet_transitions()
    # Events are held back until the port is open, so that a failed open prints only the error.
    held: list | None = []

    def show(event) -> None:
        if held is not None:
            held.append(event)
            return
        if args.json:
            print(json.dumps(_event_json(event)), flush=True)
        else:
            fields = ", ".join(f"{k}={v}" for k, v in _event_json(event).items() if k != "event")
            print(f"{type(event).__name__}: {fields}", flush=True)

    driver = _start_driver(args.port, listener=show)
    pending, held = held, None
    for event in pending:
        show(event)
    end = None if args.duration is None else time.monotonic() + args.duration
    try:
        while end is None or time.monotonic() < end:
            time.sleep(args.period)
            state = driver.snapshot()
            if state.connection == "faulted":
                raise CommandFailed(str(driver.connection.reason))
            pose = state.odometry
            battery = state.battery
            line = {
                "state": state.connection,
                "pose": [pose.x, pose.y, pose.theta],
                "velocity": [pose.linear_velocity, pose.angular_velocity],
                "battery_v": battery.voltage if battery else None,
                "battery_percent": battery.percent if battery else None,
                "frames": state.stats.frames,
                "checksum_errors": state.stats.checksum_errors,
            }
            if args.json:
                print(json.dumps(line), flush=True)
            else:
                print(f"[{state.connection}] x={pose.x:.3f} m y={pose.y:.3f} m "
                      f"theta={math.degrees(pose.theta):.1f} deg v={pose.linear_velocity:.2f} m/s "
                      f"battery={line['battery_v']} V frames={line['frames']}",
                      flush=True)  # fmt: skip
    except KeyboardInterrupt:
        pass
    except KobukiError as error:
        raise CommandFailed(str(error)) from error
    finally:
        driver.stop()
    return None


def demo_command(args: argparse.Namespace) -> CommandResult:
    from drivers.kobuki.errors import KobukiError
    from drivers.kobuki.fake_firmware import FakeKobuki
    from drivers.kobuki.square import SquareDriver

    _quiet_transitions()
    if not 0.1 <= args.side <= 5.0:
        raise BadInput(f"--side {args.side}: the square's side must be 0.1..5 m")
    if not 0.05 <= args.speed <= 0.7:
        raise BadInput(f"--speed {args.speed}: the Kobuki drives 0.05..0.7 m/s")
    printer = _PosePrinter(as_json=args.json)
    with FakeKobuki(gyro_offset_deg=12.3) as fake:
        driver = _start_driver(fake.port)
        try:
            driver.wait_until_streaming(timeout=5.0)
            time.sleep(0.1)
            driver.reset_odometry()
            start_true = fake.true_pose
            state = driver.snapshot()
            print(
                f"fake Kobuki on {fake.port}: firmware {state.firmware_version}, "
                f"udid {state.udid}; driving a {args.side:g} m square",
                file=sys.stderr,
            )
            square = SquareDriver(driver, side_m=args.side, linear_speed=args.speed,
                                  on_tick=lambda odometry: printer(odometry, fake))  # fmt: skip
            result = square.run(timeout_s=60.0 + 20.0 * args.side / args.speed)
            time.sleep(0.1)
            end_true = fake.true_pose
            odometry = driver.odometry()
        except KobukiError as error:
            raise CommandFailed(str(error)) from error
        finally:
            driver.stop()
    closure = math.hypot(end_true[0] - start_true[0], end_true[1] - start_true[1])
    odometry_error = math.hypot(odometry.x - end_true[0], odometry.y - end_true[1])
    heading_error = math.degrees(abs(math.remainder(odometry.theta - end_true[2], math.tau)))
    payload = {
        "side_m": args.side,
        "duration_s": round(result.duration_s, 3),
        "final_odometry": [odometry.x, odometry.y, odometry.theta],
        "start_true": list(start_true),
        "final_true": list(end_true),
        "closure_error_m": closure,
        "odometry_error_m": odometry_error,
        "heading_error_deg": heading_error,
        "corners": [list(corner) for corner in result.corners],
    }
    ok = closure < 0.05
    text = (
        f"square done in {result.duration_s:.1f} s\n"
        f"odometry end: x={odometry.x:+.4f} m y={odometry.y:+.4f} m "
        f"theta={math.degrees(odometry.theta):+.2f} deg\n"
        f"true end:     x={end_true[0]:+.4f} m y={end_true[1]:+.4f} m "
        f"theta={math.degrees(end_true[2]):+.2f} deg\n"
        f"distance from the start (true): {closure * 100:.2f} cm; odometry vs true: "
        f"{odometry_error * 100:.2f} cm, {heading_error:.2f} deg"
        + ("" if ok else "\nFAILED: the square did not close within 5 cm")
    )
    return CommandResult(payload=payload, text=text, ok=ok)


class _PosePrinter:
    """Prints the odometry and true pose once a second (stderr with --json, stdout without)."""

    def __init__(self, *, as_json: bool) -> None:
        self.as_json = as_json
        self.started = time.monotonic()
        self.next = self.started

    def __call__(self, odometry, fake) -> None:
        now = time.monotonic()
        if now < self.next:
            return
        self.next += 1.0
        x, y, theta = fake.true_pose
        print(f"t={now - self.started:4.1f} s odometry x={odometry.x:+.3f} y={odometry.y:+.3f} "
              f"theta={math.degrees(odometry.theta):+7.2f} deg | true x={x:+.3f} y={y:+.3f} "
              f"theta={math.degrees(theta):+7.2f} deg",
              file=sys.stderr if self.as_json else sys.stdout, flush=True)  # fmt: skip
