"""Speech inputs for the WaitForWakeWord / ListenForCommand / HearCommand leaves.

* :class:`ListenerSpeechInput` - the real path: the speech listener's events (wake word, then
  a command) from a 16 kHz stream (the microphone, or the simulated user's synthesised voice).
* :class:`TextSpeechInput` - ``--text``: the utterance goes straight to the parser.
* :class:`QueuedAudio` - an audio stream fed utterance by utterance (the simulator's user).

Both inputs block until the world answers or the leaf's cancel event is set.
"""

from __future__ import annotations

import collections
import queue
import threading
import time
from collections.abc import Iterable, Iterator
from typing import Any

from vgpn_bt.speech.recognizer import Transcript

_POLL_S = 0.05


def hearing_vocabulary(world: Any) -> Any:
    """What the recogniser's grammar can hear: the world's words plus the household default.

    A grammar of only this room's objects turns "go to that giraffe" into the nearest word it
    has ("go to that shelf") and the robot would drive off; with the common household words as
    well, a thing that is not here is heard as itself (or as another absent thing) and the
    parser, which knows only this room, says "Sorry, I can't find a ... here".
    """
    from vgpn_bt.language.vocabulary import Vocabulary

    return world.merged(Vocabulary.default())


class TextSpeechInput:
    """Utterances as text: the wake word is "heard" when an utterance arrives."""

    def __init__(self) -> None:
        self._queue: queue.Queue[str] = queue.Queue()
        self._current = ""
        self._lock = threading.Lock()

    def say(self, text: str) -> None:
        """The user says ``text`` (after the wake phrase)."""
        self._queue.put(text)

    def wait_for_wake(self, cancel: threading.Event) -> bool:
        while not cancel.is_set():
            # One reader at a time: an utterance taken by a reader cancelled meanwhile goes back
            # to the front of the queue for the next one instead of being lost.
            with self._lock:
                try:
                    utterance = self._queue.get(timeout=_POLL_S)
                except queue.Empty:
                    continue
                if cancel.is_set():
                    with self._queue.mutex:
                        self._queue.queue.appendleft(utterance)
                    return False
                self._current = utterance
            return True
        return False

    def listen(self, cancel: threading.Event) -> Transcript:
        return Transcript(text=self._current, ok=bool(self._current.strip()), error=None,
                          stt_ms=0.0)


class QueuedAudio:
    """A 16 kHz int16 stream made of the queued utterances, back to back.

    Each utterance carries its own leading and trailing silence (the simulated user's WAV);
    between utterances the stream waits instead of producing silence, so the recogniser sees
    exactly the same samples in every run (a live microphone would pace silence by the clock,
    and where the endpointer's windows fall would then vary from run to run).
    """

    _END = None

    def __init__(self) -> None:
        self._queue: queue.Queue[list[bytes] | None] = queue.Queue()
        self._closed = False

    def play(self, chunks: Iterable[bytes]) -> None:
        """Queue one utterance's audio."""
        self._queue.put(list(chunks))

    def close(self) -> None:
        """End the stream (the reader's iteration stops)."""
        self._closed = True
        self._queue.put(self._END)

    @property
    def closed(self) -> bool:
        """True after :meth:`close`: the stream ended on purpose (the listener does not reopen
        it)."""
        return self._closed

    def __iter__(self) -> Iterator[bytes]:
        while True:
            utterance = self._queue.get()
            if utterance is self._END:
                return
            yield from utterance


class ListenerSpeechInput:
    """Wake word and command events from the speech listener's own thread.

    The listener drains the audio source continuously (a live microphone must be read) and is
    paused by the speaker while the robot talks, so the robot never hears itself. Several
    leaves take turns reading the events (waiting for the wake word, listening for a command,
    listening while the robot acts); an event that reaches a reader cancelled while it waited
    is kept for the next one rather than lost.

    Args:
        listener: a started ``vgpn_bt.speech.listener.Listener``.
        stale_s: a wake event older than this when the tree starts waiting is dropped (it was
            heard while the robot was busy, e.g. stopped after a bump).
    """

    def __init__(self, listener: Any, *, stale_s: float = 2.0) -> None:
        self.listener = listener
        self.stale_s = stale_s
        self._kept: collections.deque[Any] = collections.deque()
        self._lock = threading.Lock()

    def _next_event(self, cancel: threading.Event) -> Any:
        # One reader at a time (a cancelled worker may still be polling when the next leaf's
        # starts), so events reach the readers in the order they were heard.
        with self._lock:
            if cancel.is_set():
                return None
            if self._kept:
                return self._kept.popleft()
            event = self.listener.next_event(timeout=_POLL_S)
            if event is not None and cancel.is_set():
                self._kept.append(event)
                return None
            return event

    def wait_for_wake(self, cancel: threading.Event) -> bool:
        began = time.monotonic()
        while not cancel.is_set():
            event = self._next_event(cancel)
            if event is None:
                continue
            if event.kind == "stopped":
                return False
            if event.kind == "woke" and event.stamp >= began - self.stale_s:
                return True
            # A command nobody asked for (or an old wake): not for this interaction.
        return False

    def listen(self, cancel: threading.Event) -> Any:
        while not cancel.is_set():
            event = self._next_event(cancel)
            if event is None or event.kind == "woke":
                continue
            if event.kind == "stopped":
                return Transcript(text="", ok=False, error=f"listener stopped: {event.error}",
                                  stt_ms=0.0)
            return event.transcript
        return Transcript(text="", ok=False, error="cancelled", stt_ms=0.0)
