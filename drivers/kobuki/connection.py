"""The serial connection lifecycle, a ``transitions`` LockedMachine the runtime can observe.

::

    disconnected -connect-> connecting -opened-> identifying -identified-> streaming
    streaming -lost-> stale -recovered-> streaming
    connecting / identifying / streaming / stale -port_lost-> disconnected (then connect again)
    any -fail-> faulted            any -shutdown-> disconnected

A trigger that does not apply in the current state is ignored (the reader thread and stop() may
race; the state, not the caller, decides).
"""

from __future__ import annotations

from drivers.lifecycle import Lifecycle

STATES = ("disconnected", "connecting", "identifying", "streaming", "stale", "faulted")

_TRANSITIONS = [
    {"trigger": "connect", "source": "disconnected", "dest": "connecting"},
    {"trigger": "opened", "source": "connecting", "dest": "identifying"},
    {"trigger": "identified", "source": "identifying", "dest": "streaming"},
    {"trigger": "lost", "source": "streaming", "dest": "stale"},
    {"trigger": "recovered", "source": "stale", "dest": "streaming"},
    {
        "trigger": "port_lost",
        "source": ["connecting", "identifying", "streaming", "stale"],
        "dest": "disconnected",
    },
    {"trigger": "fail", "source": "*", "dest": "faulted"},
    {"trigger": "shutdown", "source": "*", "dest": "disconnected"},
]


class ConnectionLifecycle(Lifecycle):
    """The Kobuki link: ``.state`` is one of STATES; triggers are methods (``lost(reason=...)``)."""

    STATES = STATES
    TRANSITIONS = _TRANSITIONS
    INITIAL = "disconnected"
