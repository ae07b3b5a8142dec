"""Speech inputs for the WaitForWakeWord / ListenForCommand leaves.

* :class:`AudioSpeechInput` - the real path: a 16 kHz audio stream (microphone, or the simulated
  user's synthesised voice) through ``SpeechRecognizer.wait_for_wake`` then
  ``recognize_command`` on the same stream.
* :class:`TextSpeechInput` - ``--text``: the utterance goes straight to the parser.
* :class:`QueuedAudio` - an audio stream fed utterance by utterance (the simulator's user),
  silent in between, at the pace of a real microphone.

Both inputs block until the world answers or the leaf's cancel event is set.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Iterable, Iterator
from typing import Any

from vgpn_bt.behaviours.services import Transcript

CHUNK_SAMPLES = 512
SAMPLE_RATE = 16000
_POLL_S = 0.05


class TextSpeechInput:
    """Utterances as text: the wake word is "heard" when an utterance arrives."""

    def __init__(self) -> None:
        self._queue: queue.Queue[str] = queue.Queue()
        self._current = ""

    def say(self, text: str) -> None:
        """The user says ``text`` (after the wake phrase)."""
        self._queue.put(text)

    def wait_for_wake(self, cancel: threading.Event) -> bool:
        while not cancel.is_set():
            try:
                self._current = self._queue.get(timeout=_POLL_S)
            except queue.Empty:
                continue
            return True
        return False

    def listen(self, cancel: threading.Event) -> Transcript:
        return Transcript(text=self._current, ok=bool(self._current.strip()), error=None,
                          stt_ms=0.0)


class QueuedAudio:
    """An endless 16 kHz int16 stream: queued utterances, silence between them.

    Silence is paced like a live microphone (one chunk per chunk duration); utterance audio is
    delivered as fast as it is read.
    """

    def __init__(self, *, chunk_samples: int = CHUNK_SAMPLES) -> None:
        self._queue: queue.Queue[list[bytes]] = queue.Queue()
        self._silence = bytes(2 * chunk_samples)
        self._chunk_s = chunk_samples / SAMPLE_RATE

    def play(self, chunks: Iterable[bytes]) -> None:
        """Queue one utterance's audio."""
        self._queue.put(list(chunks))

    def __iter__(self) -> Iterator[bytes]:
        while True:
            try:
                utterance = self._queue.get_nowait()
            except queue.Empty:
                time.sleep(self._chunk_s)
                yield self._silence
                continue
            yield from utterance


class AudioSpeechInput:
    """Wake word and command from one audio stream with the real recogniser.

    Args:
        recognizer: a ``vgpn_bt.speech.recognizer.SpeechRecognizer``.
        source: the audio (a ``MicrophoneSource``, a :class:`QueuedAudio`, any chunk iterable).
    """

    def __init__(self, recognizer: Any, source: Iterable[bytes]) -> None:
        self.recognizer = recognizer
        self._source = iter(source)
        self._cancel = threading.Event()
        self._stream: Iterator[bytes] | None = None

    def _chunks(self) -> Iterator[bytes]:
        for chunk in self._source:
            if self._cancel.is_set():
                return
            yield chunk

    def wait_for_wake(self, cancel: threading.Event) -> bool:
        self._cancel = cancel
        self.recognizer.reset()
        self._stream = self._chunks()
        return self.recognizer.wait_for_wake(self._stream) is not None

    def listen(self, cancel: threading.Event) -> Any:
        self._cancel = cancel
        if self._stream is None:
            self._stream = self._chunks()
        return self.recognizer.recognize_command(self._stream)
