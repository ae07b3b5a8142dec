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

from collections import deque
from collections.abc import Callable

from transitions.extensions import LockedMachine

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


class CameraConnection:
    """The model: ``.state`` is the current state name; triggers are methods (``lost(reason=...)``).

    ``history`` keeps the last 64 changes as (previous, state, reason).

    Args:
        on_change: called as ``on_change(previous, state, reason)`` after every state change.
    """

    state: str

    def __init__(self, *, on_change: Callable[[str, str, str], None] | None = None) -> None:
        self._on_change = on_change
        self.reason = ""
        self.history: deque[tuple[str, str, str]] = deque(maxlen=64)
        self.machine = LockedMachine(
            model=self,
            states=list(STATES),
            transitions=_TRANSITIONS,
            initial="disconnected",
            send_event=True,
            after_state_change="_changed",
            auto_transitions=False,
            ignore_invalid_triggers=True,
        )

    def fire(self, trigger: str, *, reason: str = "") -> bool:
        """Fire ``trigger`` if it applies in the current state (quietly skip it otherwise).

        Returns:
            True when the trigger applied.
        """
        if trigger not in self.machine.get_triggers(self.state):
            return False
        return bool(getattr(self, trigger)(reason=reason))

    def _changed(self, event) -> None:
        self.reason = event.kwargs.get("reason", "")
        self.history.append((event.transition.source, event.transition.dest, self.reason))
        if self._on_change is not None:
            self._on_change(event.transition.source, event.transition.dest, self.reason)
