"""The largest relative motions the robot makes, whoever asks for them.

One source for every source of a motion: the parser refuses a spoken "go forward 20 meters",
the tree loader (and so ``vgpn tree check``) a tree file's ``MoveBy distance="20"``, and the
navigation service a ``move_by(20)`` from code. The values are the robot config's
``navigation.max_move_m``, ``max_turn_deg`` and ``max_backup_m``.

Backing up has a cap of its own, lower than moving forward: the Kobuki's bumper and cliff
sensors face forward, so the robot backs up blind (and slowly: ``MotionConfig.max_backward_vel``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Each limit's key in the robot config.
CONFIG_KEYS = {name: f"navigation.{name}" for name in ("max_move_m", "max_turn_deg",
                                                        "max_backup_m")}
#: Room for the rounding of a limit's own value through radians or a unit scale.
_ROUNDING = 1e-9


class MotionRefused(ValueError):
    """A relative motion the robot will not make.

    Args:
        message: what was asked and the limit it breaks (naming the config key).
        prompt: the prompt catalogue key the robot says.
        fields: the prompt's placeholders.
    """

    def __init__(self, message: str, *, prompt: str, fields: dict | None = None) -> None:
        super().__init__(message)
        self.prompt = prompt
        self.fields = dict(fields or {})


@dataclass(frozen=True)
class MotionLimits:
    """The caps on one relative motion (the robot config's ``navigation`` section).

    Args:
        max_move_m: the longest straight move forward (m).
        max_turn_deg: the largest turn in place, either way (degrees).
        max_backup_m: the longest straight move backward (m).
    """

    max_move_m: float = 10.0
    max_turn_deg: float = 360.0
    max_backup_m: float = 2.0

    def check_move(self, distance_m: float) -> None:
        """Refuse a straight move (m, negative: backward) that is not finite or beyond its cap.

        Raises:
            MotionRefused: prompt ``too_far`` (``unreachable`` when not a finite number).
        """
        if not math.isfinite(distance_m):
            raise MotionRefused(f"move by {distance_m} m: not a finite distance",
                                prompt="unreachable")
        if distance_m >= 0:
            self._check("move", distance_m, self.max_move_m, "max_move_m", "meter")
        else:
            self._check("back up", -distance_m, self.max_backup_m, "max_backup_m", "meter")

    def check_turn(self, angle_deg: float) -> None:
        """Refuse a turn in place (degrees, either sign) that is not finite or beyond its cap.

        Raises:
            MotionRefused: prompt ``too_far`` (``unreachable`` when not a finite number).
        """
        if not math.isfinite(angle_deg):
            raise MotionRefused(f"turn by {angle_deg} degrees: not a finite angle",
                                prompt="unreachable")
        self._check("turn", abs(angle_deg), self.max_turn_deg, "max_turn_deg", "degree")

    @staticmethod
    def _check(motion: str, amount: float, limit: float, name: str, unit: str) -> None:
        if amount <= limit * (1.0 + _ROUNDING):
            return
        raise MotionRefused(
            f"{motion} by {_amount(amount, unit)} is beyond the limit of {_amount(limit, unit)} "
            f"({CONFIG_KEYS[name]})",
            prompt="too_far",
            fields={"motion": motion, "limit": _amount(limit, unit)},
        )


def _amount(value: float, unit: str) -> str:
    """ "1 meter", "2.5 meters": as the robot says it."""
    return f"{value:g} {unit}" if value == 1 else f"{value:g} {unit}s"
