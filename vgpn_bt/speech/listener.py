"""The listener service: wake word and commands on its own thread, delivered as events.

The thread reads the audio source without pause (a live device must be drained), waits for the
wake phrase, then for one command, and posts events:

* ``woke`` — the wake phrase was heard (with its :class:`~vgpn_bt.speech.recognizer.WakeEvent`);
* ``transcript`` — a command was recognised or rejected (``transcript.ok`` tells which);
* ``timeout`` — no speech began within the timeout after waking;
* ``stopped`` — the source ended or :meth:`Listener.stop` was called (``error`` set on failure).

While paused (the robot is speaking), the recogniser hears silence instead of the source, so it
never hears the robot; the audio is still read and dropped.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Literal

from vgpn_bt.speech.audio import AudioSource
from vgpn_bt.speech.recognizer import SpeechRecognizer, Transcript, WakeEvent

logger = logging.getLogger(__name__)

EventKind = Literal["woke", "transcript", "timeout", "stopped"]


@dataclass(frozen=True)
class ListenerEvent:
    """One thing the listener noticed.

    Args:
        kind: woke, transcript, timeout or stopped.
        stamp: time.monotonic() when it was posted.
        wake: the wake event (kind woke).
        transcript: the transcript (kinds transcript and timeout).
        error: why the listener stopped, when it failed (kind stopped).
    """

    kind: EventKind
    stamp: float
    wake: WakeEvent | None = None
    transcript: Transcript | None = None
    error: str | None = None


class Listener:
    """Runs a :class:`SpeechRecognizer` over an audio source on a background thread.

    Args:
        source: 16 kHz mono int16 chunks (microphone, file or buffer).
        recognizer: the recogniser (one per listener: it holds the stream state).
        require_wake: wait for the wake phrase before each command (False: every speech
            segment is a command).
        speech_timeout_s: after waking, how long to wait for speech before a timeout event.
        on_event: also called with every event, on the listener thread.
    """

    def __init__(
        self,
        source: AudioSource,
        recognizer: SpeechRecognizer,
        *,
        require_wake: bool = True,
        speech_timeout_s: float | None = None,
        on_event: Callable[[ListenerEvent], None] | None = None,
    ) -> None:
        self.source = source
        self.recognizer = recognizer
        self.require_wake = require_wake
        self.speech_timeout_s = (
            recognizer.speech_timeout_s if speech_timeout_s is None else speech_timeout_s
        )
        self.on_event = on_event
        self.events: queue.Queue[ListenerEvent] = queue.Queue()
        self._paused = threading.Event()
        self._stopping = threading.Event()
        self._thread: threading.Thread | None = None

    # ---- control ----

    def start(self) -> None:
        """Start the listening thread (once)."""
        if self._thread is not None:
            raise RuntimeError("the listener is already started")
        self._thread = threading.Thread(target=self._run, name="vgpn-listener", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 2.0) -> None:
        """Ask the thread to stop and wait for it (up to ``timeout`` seconds)."""
        self._stopping.set()
        if self._thread is not None:
            self._thread.join(timeout)

    @property
    def running(self) -> bool:
        """True while the thread is alive."""
        return self._thread is not None and self._thread.is_alive()

    def pause(self) -> None:
        """Stop hearing the source (the robot is about to speak)."""
        self._paused.set()

    def resume(self) -> None:
        """Hear the source again."""
        self._paused.clear()

    @property
    def paused(self) -> bool:
        """True between :meth:`pause` and :meth:`resume`."""
        return self._paused.is_set()

    @contextmanager
    def paused_while(self) -> Iterator[None]:
        """``with listener.paused_while(): speaker.say(...)``."""
        self.pause()
        try:
            yield
        finally:
            self.resume()

    def next_event(self, timeout: float | None = None) -> ListenerEvent | None:
        """The next event, or None after ``timeout`` seconds."""
        try:
            return self.events.get(timeout=timeout)
        except queue.Empty:
            return None

    def __enter__(self) -> Listener:
        self.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop()

    # ---- the thread ----

    def _gated(self) -> Iterator[bytes]:
        for chunk in self.source:
            if self._stopping.is_set():
                return
            yield bytes(len(chunk)) if self._paused.is_set() else chunk

    def _post(self, event: ListenerEvent) -> None:
        self.events.put(event)
        if self.on_event is not None:
            try:
                self.on_event(event)
            except Exception:  # a faulty subscriber must not kill listening
                logger.exception("listener on_event callback failed")

    def _run(self) -> None:
        chunks = self._gated()
        error = None
        try:
            self.recognizer.reset()
            while not self._stopping.is_set():
                if self.require_wake:
                    wake = self.recognizer.wait_for_wake(chunks)
                    if wake is None:
                        break
                    self._post(ListenerEvent(kind="woke", stamp=time.monotonic(), wake=wake))
                    transcript = self.recognizer.recognize_command(
                        chunks, timeout_s=self.speech_timeout_s
                    )
                else:
                    transcript = self.recognizer.recognize_command(chunks, timeout_s=float("inf"))
                if transcript.timed_out:
                    kind: EventKind = "timeout"
                elif transcript.error is not None and transcript.error.startswith("no speech"):
                    break  # the source ended before anything was said
                else:
                    kind = "transcript"
                self._post(ListenerEvent(kind=kind, stamp=time.monotonic(), transcript=transcript))
        except Exception as failure:  # report, never die silently
            logger.exception("listener failed")
            error = f"{type(failure).__name__}: {failure}"
        finally:
            self.recognizer.reset()
            self._post(ListenerEvent(kind="stopped", stamp=time.monotonic(), error=error))
