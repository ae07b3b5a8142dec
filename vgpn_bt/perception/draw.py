"""Draw detected skeletons (and a highlighted pointing arm) on an image."""

from __future__ import annotations

import numpy as np

from vgpn_bt.perception.keypoints import COCO18, Person
from vgpn_bt.perception.paf import LIMBS, SEED_LIMBS

PERSON_COLOURS = ((255, 80, 80), (80, 200, 255), (120, 255, 120), (255, 200, 60), (220, 120, 255))
POINTING_COLOUR = (255, 255, 0)


def draw_people(
    rgb: np.ndarray, people: list[Person], *, pointing: tuple[int, str] | None = None
) -> np.ndarray:
    """A copy of ``rgb`` with each person's limbs and keypoints drawn.

    Args:
        rgb: H×W×3 uint8.
        people: detections in its pixels.
        pointing: (person index, "left" | "right") whose eye→wrist line is drawn thick.

    Returns:
        The annotated H×W×3 uint8 image.
    """
    import cv2

    canvas = np.ascontiguousarray(rgb.copy())
    thickness = max(1, round(min(rgb.shape[:2]) / 240))

    def at(point) -> tuple[int, int]:
        return int(round(point.u)), int(round(point.v))

    for index, person in enumerate(people):
        colour = PERSON_COLOURS[index % len(PERSON_COLOURS)]
        k = person.keypoints
        for a, b in LIMBS[:SEED_LIMBS]:
            if COCO18[a] in k and COCO18[b] in k:
                cv2.line(canvas, at(k[COCO18[a]]), at(k[COCO18[b]]), colour, thickness, cv2.LINE_AA)
        for keypoint in k.values():
            cv2.circle(canvas, at(keypoint), thickness + 2, colour, -1, cv2.LINE_AA)
        if pointing is not None and pointing[0] == index:
            arm = pointing[1]
            eye = k.get(f"{arm}_eye") or k.get("left_eye" if arm == "right" else "right_eye")
            wrist = k.get(f"{arm}_wrist")
            if eye is not None and wrist is not None:
                cv2.line(canvas, at(eye), at(wrist), POINTING_COLOUR, thickness * 3, cv2.LINE_AA)
    return canvas
