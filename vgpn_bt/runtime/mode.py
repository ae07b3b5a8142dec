"""The robot mode: a transitions machine beside the tree (the tree reads it, never the reverse).

::

    booting --start--> ready --interact--> interacting --navigate--> navigating
                         ^  <----idle----      |  ^------arrive--------'
                         |                     '--------idle-----------'
    ready / interacting / navigating --estop--> estop --clear--> ready
    any but shutdown --fail--> fault --recover--> ready
    any --shutdown--> shutdown

Triggers come from the tree's leaves (wake word heard, goal sent, hazard seen) and from the
runtime (start, shutdown). A :class:`LockedMachine`, because driver callbacks may fire triggers
from their own threads.
"""

from __future__ import annotations

from drivers.lifecycle import Lifecycle

STATES = ("booting", "ready", "interacting", "navigating", "estop", "fault", "shutdown")
_ACTIVE = ["ready", "interacting", "navigating"]
TRANSITIONS = [
    {"trigger": "start", "source": "booting", "dest": "ready"},
    {"trigger": "interact", "source": "ready", "dest": "interacting"},
    {"trigger": "navigate", "source": ["ready", "interacting"], "dest": "navigating"},
    {"trigger": "arrive", "source": "navigating", "dest": "interacting"},
    {"trigger": "idle", "source": ["interacting", "navigating"], "dest": "ready"},
    {"trigger": "estop", "source": _ACTIVE, "dest": "estop"},
    {"trigger": "clear", "source": "estop", "dest": "ready"},
    {"trigger": "fail", "source": ["booting", *_ACTIVE, "estop"], "dest": "fault"},
    {"trigger": "recover", "source": "fault", "dest": "ready"},
    {"trigger": "shutdown", "source": [s for s in STATES if s != "shutdown"], "dest": "shutdown"},
]


class RobotMode(Lifecycle):
    """The model: ``.state`` is the mode; triggers are methods; ``may_<trigger>()`` asks first.

    A trigger that does not apply raises ``transitions.MachineError``: a leaf asking for motion
    from estop is a bug to see, not to skip.

    Args:
        on_change: called as ``on_change(previous, mode, reason)`` after each change.
    """

    STATES = STATES
    TRANSITIONS = TRANSITIONS
    INITIAL = "booting"
    IGNORE_INVALID_TRIGGERS = False
