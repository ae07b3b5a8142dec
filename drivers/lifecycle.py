"""The observable lifecycle every device and service machine shares.

A :class:`Lifecycle` is the model of a ``transitions`` LockedMachine (safe to trigger from a
reader thread and the caller at once): ``state`` is the current state name, each trigger is a
method taking an optional ``reason=``, and every change is kept in ``history`` and reported to an
``on_change(previous, state, reason)`` callback. Subclasses only declare their states and
transitions.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

from transitions.extensions import LockedMachine

ChangeCallback = Callable[[str, str, str], None]


class Lifecycle:
    """Base model: declare ``STATES``, ``TRANSITIONS`` and ``INITIAL`` in the subclass.

    Args:
        on_change: called as ``on_change(previous, state, reason)`` after every state change.

    A trigger that does not apply in the current state is ignored when the subclass sets
    ``IGNORE_INVALID_TRIGGERS`` (threads may race: the state, not the caller, decides); otherwise
    it raises ``transitions.MachineError``.
    """

    STATES: ClassVar[Sequence[str]] = ()
    TRANSITIONS: ClassVar[Sequence[dict[str, Any]]] = ()
    INITIAL: ClassVar[str] = ""
    IGNORE_INVALID_TRIGGERS: ClassVar[bool] = True
    HISTORY_LENGTH: ClassVar[int] = 64

    state: str

    def __init__(self, *, on_change: ChangeCallback | None = None) -> None:
        self._on_change = on_change
        self.reason = ""
        self.history: deque[tuple[str, str, str]] = deque(maxlen=self.HISTORY_LENGTH)
        self.machine = LockedMachine(
            model=self,
            states=list(self.STATES),
            transitions=[dict(t) for t in self.TRANSITIONS],
            initial=self.INITIAL or self.STATES[0],
            send_event=True,
            after_state_change="_changed",
            auto_transitions=False,
            ignore_invalid_triggers=self.IGNORE_INVALID_TRIGGERS,
        )

    def fire(self, trigger: str, *, reason: str = "") -> bool:
        """Fire ``trigger`` if it applies in the current state, quietly skip it otherwise.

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
