"""Why a pointing estimate failed, each with the prompt the robot says (speech/prompts.yaml)."""

from __future__ import annotations


class PointingFailure(Exception):
    """Base of the pointing failures. ``prompt`` is the prompt catalogue key to say."""

    prompt = "where_pointing"


class NoPerson(PointingFailure):
    """Nobody in view with an eye and a wrist detected."""

    prompt = "cant_see_you"


class NotPointing(PointingFailure):
    """People are seen but nobody's arm is raised away from the body."""

    prompt = "where_pointing"


class NoDepth(PointingFailure):
    """The eye or wrist of the pointing arm has no valid depth (a hole, or out of range)."""

    prompt = "no_depth"


class RayMissesFloor(PointingFailure):
    """The pointing ray goes up, or meets the floor beyond the allowed range."""

    prompt = "ray_misses_floor"
