"""Text to speech with espeak-ng: synthesise to WAV, play it when there is a sound device.

espeak-ng exits 0 even when it cannot reach a sound card (reference/speech-nlu.md §3), so the
Speaker always synthesises to a file and plays that file itself through sounddevice, only when
PortAudio lists an output device; otherwise it logs what it would have said. Synthesised WAVs
are cached by (voice, rate, text), so the catalogue's prompts are made once.

While it speaks the robot is deaf (the listener is paused so that it does not hear itself);
speaking listeners (:meth:`Speaker.add_speaking_listener`) are told just before and just after,
so that the navigation can hold the base still while "stop" cannot be heard.
"""

from __future__ import annotations

import hashlib
import logging
import shutil
import subprocess
import tempfile
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from vgpn_bt.speech.audio import NoAudioDevice, output_devices, read_wav
from vgpn_bt.speech.prompts import PromptCatalogue

logger = logging.getLogger(__name__)


class TtsError(Exception):
    """espeak-ng is missing or produced no audio; the message says which and why."""


class Pausable(Protocol):
    """Anything that stops listening while the robot speaks (the Listener)."""

    def pause(self) -> None: ...

    def resume(self) -> None: ...


@dataclass(frozen=True)
class Spoken:
    """One utterance the robot made.

    Args:
        text: what was said.
        wav: the synthesised file.
        played: True when it went to a sound device; False when it was only logged.
        duration_s: the audio's length.
    """

    text: str
    wav: Path
    played: bool
    duration_s: float


class Speaker:
    """The robot's voice.

    Args:
        voice: an espeak-ng voice ("en-us", "en-us+klatt", ...).
        rate_wpm: speaking rate in words per minute.
        cache_dir: where synthesised WAVs are kept (a private temporary directory when None).
        catalogue: the prompt catalogue for :meth:`say_prompt` (the packaged one when None).
        listener: paused while speaking, so the robot does not hear itself.
        play: True to require a sound device, False never to play, None to play when there is
            an output device.
        executable: the espeak-ng program.
    """

    def __init__(
        self,
        *,
        voice: str = "en-us",
        rate_wpm: int = 160,
        cache_dir: str | Path | None = None,
        catalogue: PromptCatalogue | None = None,
        listener: Pausable | None = None,
        play: bool | None = None,
        executable: str = "espeak-ng",
    ) -> None:
        found = shutil.which(executable)
        if found is None:
            raise TtsError(f"{executable} is not installed (apt-get install espeak-ng)")
        self.executable = found
        self._check_voice(voice)
        self.voice = voice
        self.rate_wpm = rate_wpm
        if cache_dir is None:
            self._tempdir = tempfile.TemporaryDirectory(prefix="vgpn-tts-")
            cache_dir = self._tempdir.name
        self.cache_dir = Path(cache_dir)
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        self.catalogue = PromptCatalogue.load() if catalogue is None else catalogue
        self.listener = listener
        self._play = play
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="vgpn-tts")
        self._lock = threading.Lock()
        self._speaking_listeners: list[Callable[[bool], None]] = []
        self.history: list[Spoken] = []

    def add_speaking_listener(self, callback: Callable[[bool], None]) -> None:
        """Call ``callback(True)`` before each utterance, before the listener is paused, and
        ``callback(False)`` after it, once the listener hears again (also when playing fails).

        Called on the speaking thread; an exception in a callback is logged, never raised.
        """
        self._speaking_listeners.append(callback)

    def _check_voice(self, voice: str) -> None:
        # espeak-ng falls back to its default voice, silently and with exit 0, on a bad name.
        base, _, variant = voice.partition("+")
        if base.lower() not in self._voice_names() or (
            variant and variant.lower() not in self._voice_names("variant")
        ):
            raise TtsError(
                f"espeak-ng has no voice {voice!r} (see espeak-ng --voices and --voices=variant)"
            )

    def _voice_names(self, kind: str | None = None) -> set[str]:
        option = "--voices" if kind is None else f"--voices={kind}"
        listing = subprocess.run(
            [self.executable, option], capture_output=True, text=True, check=False
        ).stdout
        names: set[str] = set()
        for line in listing.splitlines()[1:]:
            fields = line.split()
            if len(fields) >= 5:  # Pty Language Age/Gender VoiceName File [Other languages]
                names.update({fields[1].lower(), fields[3].lower(), fields[4].lower()})
                names.add(fields[4].rsplit("/", 1)[-1].lower())
        return names

    # ---- synthesis ----

    def synthesize(self, text: str) -> Path:
        """The WAV for ``text`` (espeak-ng's 22050 Hz mono), made once and cached.

        Raises:
            TtsError: empty text, or espeak-ng failed or wrote no audio.
        """
        text = " ".join(text.split())
        if not text:
            raise TtsError("nothing to say: the text is empty")
        key = hashlib.sha256(f"{self.voice}|{self.rate_wpm}|{text}".encode()).hexdigest()[:24]
        path = self.cache_dir / f"{key}.wav"
        with self._lock:
            if path.exists() and path.stat().st_size > 44:
                return path
            partial = path.with_suffix(".part.wav")
            command = [self.executable, "-v", self.voice, "-s", str(self.rate_wpm), "-w"]
            result = subprocess.run(
                [*command, str(partial), "--", text], capture_output=True, text=True, check=False
            )
            if result.returncode != 0 or not partial.exists() or partial.stat().st_size <= 44:
                partial.unlink(missing_ok=True)
                raise TtsError(
                    f"espeak-ng (voice {self.voice!r}) wrote no audio for {text!r}: "
                    f"exit {result.returncode}, {result.stderr.strip() or 'no message'}"
                )
            partial.replace(path)
        return path

    def prefetch(self, keys: tuple[str, ...] | None = None) -> None:
        """Synthesise catalogue prompts ahead of time (those without fields; all when None)."""
        for key in self.catalogue.keys() if keys is None else keys:
            template = self.catalogue.prompts[key]
            if "{" not in template:
                self.synthesize(template)

    # ---- speaking ----

    def say(self, text: str, *, block: bool = True) -> Spoken | Future[Spoken]:
        """Say ``text``: utterances are spoken one at a time, in order.

        Args:
            text: what to say.
            block: wait until it has been said; False returns a Future at once.

        Returns:
            The :class:`Spoken` record (``block=True``) or a Future of it.

        Raises:
            TtsError: synthesis failed (raised from the Future when not blocking).
            NoAudioDevice: ``play=True`` was asked for and there is no output device.
        """
        future = self._worker.submit(self._speak, text)
        return future.result() if block else future

    def say_prompt(self, key: str, *, block: bool = True, **fields: object) -> Spoken | Future:
        """Say a catalogue prompt (``say_prompt("no_such_object", object="chair")``)."""
        return self.say(self.catalogue.text(key, **fields), block=block)

    def _speak(self, text: str) -> Spoken:
        path = self.synthesize(text)
        samples, rate = read_wav(path)
        duration = samples.shape[0] / rate
        device = self._output_available()
        # Told before the robot goes deaf and after it hears again: the whole deaf time.
        self._tell_speaking(True)
        try:
            if self.listener is not None:
                self.listener.pause()
            try:
                if device:
                    import sounddevice

                    sounddevice.play(samples, samplerate=rate, blocking=True)
                else:
                    logger.info("say (no sound device, not played): %s", text)
            finally:
                if self.listener is not None:
                    self.listener.resume()
        finally:
            self._tell_speaking(False)
        spoken = Spoken(text=" ".join(text.split()), wav=path, played=device, duration_s=duration)
        self.history.append(spoken)
        return spoken

    def _tell_speaking(self, speaking: bool) -> None:
        for callback in list(self._speaking_listeners):
            try:
                callback(speaking)
            except Exception:
                logger.exception("speaking listener %r failed (speaking=%s)", callback, speaking)

    def _output_available(self) -> bool:
        if self._play is False:
            return False
        try:
            available = bool(output_devices())
        except NoAudioDevice:
            available = False
        if self._play and not available:
            from vgpn_bt.speech.audio import describe_devices

            raise NoAudioDevice(f"no sound output device: {describe_devices()}")
        return available

    def close(self) -> None:
        """Finish queued utterances and stop the worker."""
        self._worker.shutdown(wait=True)

    def __enter__(self) -> Speaker:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
