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

from collections.abc import Callable

from transitions.extensions import LockedMachine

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


class RobotMode:
    """The model: ``.state`` is the mode; triggers are methods; ``may_<trigger>()`` asks first.

    Args:
        on_change: called as ``on_change(previous, mode)`` after each change.
    """

    state: str

    def __init__(self, *, on_change: Callable[[str, str], None] | None = None) -> None:
        self._on_change = on_change
        self.history: list[tuple[str, str]] = []
        self.machine = LockedMachine(
            model=self,
            states=list(STATES),
            transitions=TRANSITIONS,
            initial="booting",
            auto_transitions=False,
            send_event=True,
            after_state_change="_changed",
        )

    def _changed(self, event) -> None:
        change = (event.transition.source, event.transition.dest)
        self.history.append(change)
        if self._on_change is not None:
            self._on_change(*change)
