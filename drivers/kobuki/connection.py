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

from collections.abc import Callable

from transitions.extensions import LockedMachine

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


class ConnectionLifecycle:
    """The model: ``.state`` is the current state name; triggers are methods (``lost(reason=...)``).

    Args:
        on_change: called as ``on_change(previous, state, reason)`` after every state change.
    """

    state: str

    def __init__(self, *, on_change: Callable[[str, str, str], None] | None = None) -> None:
        self._on_change = on_change
        self.reason = ""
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

    def _changed(self, event) -> None:
        self.reason = event.kwargs.get("reason", "")
        if self._on_change is not None:
            self._on_change(event.transition.source, event.transition.dest, self.reason)
