"""``vgpn camera``: inspect an OpenNI2 device or recording, record .oni files, dump recordings.

* ``vgpn camera info [URI]`` — what the device (first one by default, ``Dummy``, or an .oni
  file) is, its modes and intrinsics; for a file also its streams, codecs and frame counts.
* ``vgpn camera record OUT.oni [--uri URI] [--frames N]`` — grab N RGB-D pairs from a device
  with our camera class and write them with our writer (OpenNI2's own Recorder writes files that
  do not play back from devices without a cropping property, such as ``Dummy``).
* ``vgpn camera play FILE.oni [--out DIR]`` — play a recording through libOpenNI2, optionally
  dumping ``rgb_NNNNN.png`` (8-bit RGB) and ``depth_NNNNN.png`` (16-bit, millimetres).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

from vgpn_bt.cli import BadInput, CommandFailed, CommandResult, add_command, add_group


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``camera`` group."""
    group = add_group(subparsers, "camera", help="Xtion / OpenNI2 camera tools")
    info = add_command(group, "info", handler=_info, help="describe a device or .oni recording")
    info.add_argument(
        "uri", nargs="?", default=None, help="device URI or .oni file (default: first device)"
    )
    _mode_options(info, default="device")

    record = add_command(
        group, "record", handler=_record, help="record RGB-D pairs to an .oni file"
    )
    record.add_argument("out", type=Path, help="the .oni file to write")
    record.add_argument(
        "--uri", default=None, help="device URI, e.g. Dummy (default: first device)"
    )
    record.add_argument("--frames", type=int, default=30, help="pairs to record (default 30)")
    record.add_argument("--depth-codec", default="16zT", choices=["16zT", "16zP", "NONE"])
    record.add_argument("--color-codec", default="NONE", choices=["NONE", "JPEG"])
    record.add_argument("--jpeg-quality", type=int, default=95)
    record.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for each pair")
    _mode_options(record, default=None)

    play = add_command(group, "play", handler=_play, help="play an .oni recording, dump PNGs")
    play.add_argument("file", type=Path, help="the .oni recording")
    play.add_argument("--out", type=Path, default=None, help="directory for PNG dumps")
    play.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for each pair")


def _mode_options(parser: argparse.ArgumentParser, *, default: str | None) -> None:
    hint = "WxH@FPS [FORMAT] (e.g. 320x240@30) or 'device' for the device's current mode"
    parser.add_argument("--depth-mode", default=default, help=f"depth mode: {hint}")
    parser.add_argument("--color-mode", default=default, help=f"colour mode: {hint}")


def _modes(args: argparse.Namespace) -> dict[str, Any]:
    from drivers.xtion.camera import DEVICE_MODE
    from drivers.xtion.modes import VideoMode

    def parse(text: str | None, default_format: str) -> VideoMode | str | None:
        if text is None or text == DEVICE_MODE:
            return text
        try:
            return VideoMode.parse(text, default_format=default_format)
        except ValueError as error:
            raise BadInput(str(error)) from error

    return {
        "depth_mode": parse(args.depth_mode, "DEPTH_1_MM"),
        "color_mode": parse(args.color_mode, "RGB888"),
    }


def _open(uri: str | None, **options: Any):
    """Open a camera, mapping its errors onto the CLI's exit codes."""
    # The connection machine's every transition is an INFO line from transitions: too chatty.
    logging.getLogger("transitions").setLevel(logging.WARNING)
    from drivers.xtion.camera import CameraError, OpenNI2Camera
    from drivers.xtion.library import OpenNI2Unavailable
    from drivers.xtion.modes import UnsupportedMode
    from drivers.xtion.oni_reader import OniFormatError

    camera = OpenNI2Camera(uri, **options)
    try:
        return camera.open()
    except (OniFormatError, UnsupportedMode) as error:
        raise BadInput(str(error)) from error
    except (CameraError, OpenNI2Unavailable) as error:
        raise CommandFailed(str(error)) from error


def _info(args: argparse.Namespace) -> CommandResult:
    from drivers.xtion.oni_reader import OniFileInfo

    camera = _open(args.uri, **_modes(args))
    try:
        payload = camera.info.as_dict()
        recording: OniFileInfo | None = camera.recording
    finally:
        camera.close()
    if recording is not None:
        payload["recording"] = {
            "size_bytes": recording.size_bytes,
            "version": ".".join(map(str, recording.version)),
            "streams": [
                {
                    "name": s.name,
                    "codec": s.codec,
                    "mode": str(s.mode),
                    "frames": s.frames,
                    "first_timestamp_us": s.first_timestamp_us,
                    "last_timestamp_us": s.last_timestamp_us,
                    "seek_table": s.has_seek_table,
                }
                for s in recording.streams
            ],
        }
    i = payload["intrinsics"]
    kind = ", recording" if payload["is_file"] else ""
    on_off = {True: "on", False: "off"}
    lines = [
        f"{payload['uri']}  ({payload['vendor']} {payload['name']}{kind})",
        f"depth  {payload['depth_mode']}  offered: {', '.join(payload['supported_depth_modes'])}",
        f"colour {payload['color_mode']}  offered: {', '.join(payload['supported_color_modes'])}",
        f"registration {on_off[payload['registration']]}, sync {on_off[payload['sync']]}",
        f"intrinsics fx={i['fx']:.3f} fy={i['fy']:.3f} cx={i['cx']} cy={i['cy']} "
        f"({i['width']}x{i['height']})",
    ]
    for s in payload.get("recording", {}).get("streams", []):
        lines.append(f"stream {s['name']}: {s['codec']} {s['mode']}, {s['frames']} frames")
    return CommandResult(payload=payload, text="\n".join(lines))


def _record(args: argparse.Namespace) -> CommandResult:
    from drivers.xtion.camera import CameraError
    from drivers.xtion.oni_writer import OniWriter

    if args.frames < 1:
        raise BadInput(f"--frames must be at least 1, got {args.frames}")
    if args.out.suffix != ".oni":
        raise BadInput(f"{args.out}: the output file must end in .oni")
    camera = _open(args.uri, **_modes(args))
    try:
        info = camera.info
        fov = info.fov_rad or _xtion_fov()
        with OniWriter(
            args.out,
            depth_mode=info.depth_mode,
            color_mode=info.color_mode,
            depth_codec=args.depth_codec,
            color_codec=args.color_codec,
            hfov_rad=fov[0],
            vfov_rad=fov[1],
            jpeg_quality=args.jpeg_quality,
        ) as writer:
            start_depth = start_color = None
            for _ in range(args.frames):
                try:
                    frame = camera.grab(timeout_s=args.timeout)
                except CameraError as error:
                    raise CommandFailed(f"recording stopped: {error}") from error
                # Recordings start at 0, as OpenNI2's recorder makes them.
                start_depth = frame.timestamp_us if start_depth is None else start_depth
                start_color = frame.color_timestamp_us if start_color is None else start_color
                writer.write_depth(frame.depth_mm, timestamp_us=frame.timestamp_us - start_depth)
                writer.write_color(frame.rgb, timestamp_us=frame.color_timestamp_us - start_color)
        summaries = writer.close()
    finally:
        camera.close()
    payload = {
        "out": str(args.out),
        "uri": info.uri,
        "frames": args.frames,
        "streams": [
            {
                "name": s.name,
                "codec": s.codec,
                "mode": str(s.mode),
                "frames": s.frames,
                "payload_bytes": s.payload_bytes,
            }
            for s in summaries
        ],
    }
    return CommandResult(
        payload=payload, text=f"wrote {args.frames} RGB-D pairs from {info.uri} to {args.out}"
    )


def _xtion_fov() -> tuple[float, float]:
    from drivers.xtion.frame import XTION_HFOV_RAD, XTION_VFOV_RAD

    return XTION_HFOV_RAD, XTION_VFOV_RAD


def _play(args: argparse.Namespace) -> CommandResult:
    from PIL import Image

    from drivers.xtion.camera import CameraError, EndOfRecording

    if args.file.suffix != ".oni":
        raise BadInput(f"{args.file}: not an .oni recording")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
    camera = _open(args.file)
    pairs = []
    try:
        while True:
            try:
                frame = camera.grab(timeout_s=args.timeout)
            except EndOfRecording:
                break
            except CameraError as error:
                raise CommandFailed(
                    f"{args.file}: playback stopped after {len(pairs)} pairs: {error}"
                ) from error
            entry: dict[str, Any] = {
                "frame_index": frame.frame_index,
                "timestamp_us": frame.timestamp_us,
                "color_frame_index": frame.color_frame_index,
                "color_timestamp_us": frame.color_timestamp_us,
                "valid_depth_fraction": float((frame.depth_mm > 0).mean()),
            }
            if args.out is not None:
                rgb_path = args.out / f"rgb_{frame.frame_index:05d}.png"
                depth_path = args.out / f"depth_{frame.frame_index:05d}.png"
                Image.fromarray(frame.rgb).save(rgb_path)
                Image.fromarray(frame.depth_mm).save(depth_path)  # 16-bit greyscale PNG
                entry.update(rgb=str(rgb_path), depth=str(depth_path))
            pairs.append(entry)
        info = camera.info.as_dict()
    finally:
        camera.close()
    payload = {
        "file": str(args.file),
        "pairs": pairs,
        "count": len(pairs),
        "intrinsics": info["intrinsics"],
    }
    where = f", PNGs in {args.out}" if args.out is not None else ""
    return CommandResult(payload=payload, text=f"{args.file}: {len(pairs)} RGB-D pairs{where}")
