"""The camera connection lifecycle, a ``transitions`` LockedMachine the runtime can observe.

::

    disconnected -connect-> connecting -opened-> configuring -configured-> streaming
    streaming -stalled-> stale -resumed-> streaming
    connecting / configuring / streaming / stale -lost-> disconnected (then connect again)
    streaming / stale -ended-> ended          (a recording played to its end, repeat off)
    any -fail-> faulted                       (bad file, unsupported mode: reconnecting is futile)
    any -shutdown-> disconnected              (close())

A trigger that does not apply in the current state is ignored: the reader thread, OpenNI2's
device callbacks and close() may race, and the state, not the caller, decides.
"""

from __future__ import annotations

from drivers.lifecycle import Lifecycle

STATES = ("disconnected", "connecting", "configuring", "streaming", "stale", "ended", "faulted")

_TRANSITIONS = [
    {"trigger": "connect", "source": "disconnected", "dest": "connecting"},
    {"trigger": "opened", "source": "connecting", "dest": "configuring"},
    {"trigger": "configured", "source": "configuring", "dest": "streaming"},
    {"trigger": "stalled", "source": "streaming", "dest": "stale"},
    {"trigger": "resumed", "source": "stale", "dest": "streaming"},
    {
        "trigger": "lost",
        "source": ["connecting", "configuring", "streaming", "stale"],
        "dest": "disconnected",
    },
    {"trigger": "ended", "source": ["streaming", "stale"], "dest": "ended"},
    {"trigger": "fail", "source": "*", "dest": "faulted"},
    {"trigger": "shutdown", "source": "*", "dest": "disconnected"},
]


class CameraConnection(Lifecycle):
    """The camera link: ``.state`` is one of STATES; ``history`` keeps the last 64 changes."""

    STATES = STATES
    TRANSITIONS = _TRANSITIONS
    INITIAL = "disconnected"
