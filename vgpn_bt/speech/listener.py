"""The listener service: wake word and commands on its own thread, delivered as events.

The thread reads the audio source without pause (a live device must be drained), waits for the
wake phrase, then for one command, and posts events:

* ``woke`` — the wake phrase was heard (with its :class:`~vgpn_bt.speech.recognizer.WakeEvent`);
* ``transcript`` — a command was recognised or rejected (``transcript.ok`` tells which);
* ``timeout`` — no speech began within the timeout after waking;
* ``stopped`` — the source ended or :meth:`Listener.stop` was called (``error`` set on failure).

While paused (the robot is speaking), the recogniser hears silence instead of the source, so it
never hears the robot; the audio is still read and dropped.

A live source (the microphone) may go away: given ``reopen_backoff_s``, a source whose stream
fails or ends while the listener runs is *lost* (:attr:`Listener.source_lost`: the robot is
deaf) and reopened with back-off until it is back; what was being said then is dropped, not
taken for a command. A source its owner closed (``source.closed``) ends the listener.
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

#: (first, longest) seconds between attempts to reopen a live source that went away (the
#: Kobuki driver's pattern; slower than its port's, since a robot that cannot hear stands still).
LIVE_REOPEN_BACKOFF_S = (0.1, 2.0)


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
        reopen_backoff_s: (first, longest) wait between attempts to reopen a lost source
            (``source.open()``, or iterating it again), doubling from one to the other; None:
            the source failing or ending ends the listener (a file).
    """

    def __init__(
        self,
        source: AudioSource,
        recognizer: SpeechRecognizer,
        *,
        require_wake: bool = True,
        speech_timeout_s: float | None = None,
        on_event: Callable[[ListenerEvent], None] | None = None,
        reopen_backoff_s: tuple[float, float] | None = None,
    ) -> None:
        self.source = source
        self.recognizer = recognizer
        self.require_wake = require_wake
        self.speech_timeout_s = (
            recognizer.speech_timeout_s if speech_timeout_s is None else speech_timeout_s
        )
        self.on_event = on_event
        self.reopen_backoff_s = reopen_backoff_s
        self.events: queue.Queue[ListenerEvent] = queue.Queue()
        self._paused = threading.Event()
        self._stopping = threading.Event()
        self._source_lost = threading.Event()
        # The listener thread's own: lost and no sample heard since; the next reopen's wait.
        self._unheard_since_lost = False
        self._backoff_s = 0.0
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

    @property
    def source_lost(self) -> bool:
        """True from the source failing (or ending) until it is open again: the robot is deaf."""
        return self._source_lost.is_set()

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
        chunks = iter(self.source)
        while not self._stopping.is_set():
            try:
                chunk = next(chunks)
            except StopIteration:
                self._lose_unless_ended("its stream ended")
                return
            except Exception as failure:
                if self.reopen_backoff_s is None:
                    raise
                self._lose_unless_ended(f"{type(failure).__name__}: {failure}")
                return
            if self._stopping.is_set():
                return
            if self._unheard_since_lost:
                self._unheard_since_lost = False
                logger.warning("the audio source is back: listening again")
            yield bytes(len(chunk)) if self._paused.is_set() else chunk

    def _ended_on_purpose(self) -> bool:
        return self._stopping.is_set() or bool(getattr(self.source, "closed", False))

    def _lose_unless_ended(self, why: str) -> None:
        """A live source that failed or ended by itself is lost (and will be reopened)."""
        if self.reopen_backoff_s is None or self._ended_on_purpose():
            return
        self._source_lost.set()
        if self._unheard_since_lost:  # reopened, and lost again before a sample came
            logger.debug("the audio source is lost again (%s)", why)
            return
        self._unheard_since_lost = True
        self._backoff_s, longest = self.reopen_backoff_s
        logger.warning("the audio source is lost (%s): nothing is heard until it is back; "
                       "reopening it every %g..%g s", why, self._backoff_s, longest)

    def _reopen(self) -> bool:
        """Reopen the lost source with back-off: True once it is open, False when stopped.

        The wait doubles from attempt to attempt (a source that opens but gives nothing
        counts as a failed attempt) and starts short again once audio has come."""
        _, longest = self.reopen_backoff_s
        while not self._stopping.wait(self._backoff_s):
            if self._ended_on_purpose():
                return False
            self._backoff_s = min(2.0 * self._backoff_s, longest)
            reopen = getattr(self.source, "open", None)
            try:
                if reopen is not None:
                    reopen()
            except Exception as failure:  # still unplugged
                logger.debug("reopening the audio source: %s", failure)
                continue
            self._source_lost.clear()
            return True
        return False

    def _post(self, event: ListenerEvent) -> None:
        self.events.put(event)
        if self.on_event is not None:
            try:
                self.on_event(event)
            except Exception:  # a faulty subscriber must not kill listening
                logger.exception("listener on_event callback failed")

    def _run(self) -> None:
        error = None
        try:
            while not self._stopping.is_set():
                self.recognizer.reset()  # a new stream (a reopened source) starts afresh
                self._listen(self._gated())
                if not self.source_lost or not self._reopen():
                    break
        except Exception as failure:  # report, never die silently
            logger.exception("listener failed")
            error = f"{type(failure).__name__}: {failure}"
        finally:
            self.recognizer.reset()
            self._post(ListenerEvent(kind="stopped", stamp=time.monotonic(), error=error))

    def _listen(self, chunks: Iterator[bytes]) -> None:
        """Wake word and command events until the stream ends (or is lost, or stop)."""
        while not self._stopping.is_set():
            if self.require_wake:
                wake = self.recognizer.wait_for_wake(chunks)
                if wake is None or self.source_lost:
                    return
                self._post(ListenerEvent(kind="woke", stamp=time.monotonic(), wake=wake))
                transcript = self.recognizer.recognize_command(
                    chunks, timeout_s=self.speech_timeout_s
                )
            else:
                transcript = self.recognizer.recognize_command(chunks, timeout_s=float("inf"))
            if self.source_lost:
                return  # cut off when the source went away: not a command anyone finished
            if transcript.timed_out:
                kind: EventKind = "timeout"
            elif transcript.error is not None and transcript.error.startswith("no speech"):
                return  # the source ended before anything was said
            else:
                kind = "transcript"
            self._post(ListenerEvent(kind=kind, stamp=time.monotonic(), transcript=transcript))
