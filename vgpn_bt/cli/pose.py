"""``vgpn pose IMAGE [--out PNG]``: people and keypoints on a photo (DESIGN.md §5)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from vgpn_bt.cli import BadInput, CommandFailed, CommandResult, add_command


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``vgpn pose``."""
    pose = add_command(
        subparsers,
        "pose",
        handler=pose_command,
        help="detect people (COCO-18 keypoints) in an image; draw skeletons and the pointing arm",
    )
    pose.add_argument("image", help="the photo (PNG, JPEG, ...)")
    pose.add_argument("--out", metavar="PNG", help="write the annotated image here")
    pose.add_argument(
        "--net-size",
        metavar="WxH",
        default=None,
        help="network input box, e.g. 432x324 (default 320x240; larger is slower and finer)",
    )


def _net_size(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError as error:
        raise BadInput(f"--net-size {text!r}: expected WIDTHxHEIGHT, e.g. 432x368") from error
    if width < 16 or height < 16:
        raise BadInput(f"--net-size {text!r}: at least 16x16")
    return width, height


def read_image(path: Path):
    """The image as H×W×3 uint8 RGB. Raises BadInput naming the file if it cannot be read."""
    import numpy as np
    from PIL import Image

    from vgpn_bt import image_file

    try:
        # Pillow's own decompression-bomb limit (a quarter GiB of 24-bit RGB): above any
        # camera's ~50 Mpx photo, and the network sees a small resize of it anyway.
        image = image_file.read_image(path, max_pixels=Image.MAX_IMAGE_PIXELS)
    except image_file.ImageFileError as error:
        raise BadInput(str(error)) from None
    return np.asarray(image.convert("RGB"), dtype=np.uint8)


def pose_command(args: argparse.Namespace) -> CommandResult:
    """Run the pose network on ``args.image``.

    Raises:
        BadInput: the image cannot be read, or the options are malformed.
        CommandFailed: the model is missing or fails its hash check (run ``vgpn models fetch``).
    """
    from vgpn_bt.perception import models
    from vgpn_bt.perception.estimator import DEFAULT_NET_SIZE, ImageError, OpenPoseEstimator
    from vgpn_bt.pointing.ray import pointing_arm_2d

    path = Path(args.image)
    rgb = read_image(path)
    net_size = _net_size(args.net_size) or DEFAULT_NET_SIZE
    try:
        estimator = OpenPoseEstimator(net_size=net_size)
    except models.ModelError as error:
        raise CommandFailed(str(error)) from error
    try:
        people = estimator.estimate(rgb)
    except ImageError as error:
        raise BadInput(f"{path}: {error}") from error

    pointing = None
    for index, person in enumerate(people):
        arm = pointing_arm_2d(person)
        if arm is not None and (pointing is None or math.degrees(arm[1]) > pointing["angle_deg"]):
            pointing = {"person": index, "arm": arm[0], "angle_deg": math.degrees(arm[1])}
    payload = {
        "model": models.MODEL_NAME,
        "ms": round(estimator.timings.total_ms, 1),
        "network_ms": round(estimator.timings.network_ms, 1),
        "grouping_ms": round(estimator.timings.grouping_ms, 1),
        "image": {"path": str(path), "width": int(rgb.shape[1]), "height": int(rgb.shape[0])},
        "people": [person.to_json() for person in people],
        "pointing_2d": pointing,
    }
    lines = [f"{len(people)} person(s) in {path} ({payload['ms']} ms)"]
    for index, person in enumerate(people):
        found = len(person.keypoints)
        lines.append(f"  person {index}: score {person.score:.2f}, {found} keypoints")
    if args.out:
        from PIL import Image

        from vgpn_bt.perception.draw import draw_people

        highlight = None if pointing is None else (pointing["person"], pointing["arm"])
        out = Path(args.out)
        try:
            Image.fromarray(draw_people(rgb, people, pointing=highlight)).save(out, format="PNG")
        except OSError as error:
            raise BadInput(f"{out}: cannot write ({error})") from error
        payload["out"] = str(out)
        lines.append(f"  drawn: {out}")
    return CommandResult(payload=payload, text="\n".join(lines))
