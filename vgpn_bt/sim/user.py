"""The simulated user's voice: "hey robot, <command>" synthesised to a 16 kHz mono WAV.

The wake phrase and the command are synthesised separately and joined by a short pause, with
silence before and after, the layout the speech path was measured with (reference: speech-nlu
§2). flite's ``slt`` voice is the default (the most reliable with pocketsphinx); espeak-ng is the
fallback when flite is missing. WAVs are cached by their text and settings.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import tempfile
import wave
from collections.abc import Iterator
from pathlib import Path

import numpy as np

SAMPLE_RATE = 16000
ENGINES = ("flite", "espeak-ng")


class SynthesisError(RuntimeError):
    """No speech engine could synthesise the text (the message says which and why)."""


class SimUser:
    """Speaks the scenario's utterances.

    Args:
        wake_phrase: said before every command.
        voice: the flite voice (slt, rms, awb, kal, ...) or, for espeak-ng, its voice name.
        engine: "flite", "espeak-ng", or None for flite when installed, else espeak-ng.
        cache_dir: where WAVs are kept (default: a per-user temporary folder).
        lead_silence_s, gap_s, trail_silence_s: silence before the wake phrase, between it and
            the command, and after the command.
    """

    def __init__(
        self,
        *,
        wake_phrase: str = "hey robot",
        voice: str = "slt",
        engine: str | None = None,
        cache_dir: str | Path | None = None,
        lead_silence_s: float = 1.0,
        gap_s: float = 0.4,
        trail_silence_s: float = 1.0,
    ) -> None:
        if engine is None:
            engine = "flite" if shutil.which("flite") else "espeak-ng"
        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
        if engine == "espeak-ng" and voice == "slt":
            voice = "en-us"  # slt is a flite voice
        self.wake_phrase = wake_phrase
        self.voice = voice
        self.engine = engine
        self.cache_dir = Path(
            cache_dir
            if cache_dir is not None
            else Path(tempfile.gettempdir()) / f"vgpn-sim-user-{os.getuid()}"
        )
        self.lead_silence_s = lead_silence_s
        self.gap_s = gap_s
        self.trail_silence_s = trail_silence_s

    def utterance(self, say: str) -> str:
        """The full text spoken: ``"<wake phrase>, <say>"``."""
        return f"{self.wake_phrase}, {say}"

    def synthesize(self, say: str) -> Path:
        """The WAV file of the wake phrase followed by ``say`` (16 kHz mono int16).

        Raises:
            SynthesisError: the engine is missing or failed.
        """
        key = hashlib.sha1(
            repr(
                (self.engine, self.voice, self.wake_phrase, say, self.lead_silence_s,
                 self.gap_s, self.trail_silence_s)
            ).encode()
        ).hexdigest()[:12]
        slug = re.sub(r"[^a-z0-9]+", "_", say.lower()).strip("_")[:40] or "utterance"
        target = self.cache_dir / f"{slug}-{key}.wav"
        if target.is_file():
            return target
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        samples = np.concatenate(
            [
                _silence(self.lead_silence_s),
                self._speech(self.wake_phrase),
                _silence(self.gap_s),
                self._speech(say),
                _silence(self.trail_silence_s),
            ]
        )
        # Write to a temporary name first so a concurrent reader never sees half a file.
        partial = target.with_suffix(f".{os.getpid()}.part")
        _write_wav(partial, samples)
        partial.replace(target)
        return target

    def pcm(self, say: str) -> bytes:
        """The synthesised audio as raw little-endian int16 bytes."""
        with wave.open(str(self.synthesize(say)), "rb") as wav:
            return wav.readframes(wav.getnframes())

    def chunks(self, say: str, *, chunk_samples: int = 512) -> Iterator[bytes]:
        """The audio in chunks of ``chunk_samples`` samples (the last one may be shorter)."""
        data = self.pcm(say)
        step = chunk_samples * 2
        for start in range(0, len(data), step):
            yield data[start : start + step]

    def _speech(self, text: str) -> np.ndarray:
        """One phrase as 16 kHz int16 samples, via the engine and (if needed) sox."""
        with tempfile.TemporaryDirectory(prefix="vgpn-tts-") as tmp:
            raw = Path(tmp) / "raw.wav"
            if self.engine == "flite":
                _check_flite_voice(self.voice)
                command = ["flite", "-voice", self.voice, "-t", text, "-o", str(raw)]
            else:
                command = ["espeak-ng", "-v", self.voice, "-s", "150", "-w", str(raw), text]
            _run(command)
            with wave.open(str(raw), "rb") as wav:
                rate, channels, width = wav.getframerate(), wav.getnchannels(), wav.getsampwidth()
            if (rate, channels, width) != (SAMPLE_RATE, 1, 2):
                converted = Path(tmp) / "16k.wav"
                _run(["sox", str(raw), "-r", str(SAMPLE_RATE), "-c", "1", "-b", "16",
                      str(converted)])
                raw = converted
            with wave.open(str(raw), "rb") as wav:
                return np.frombuffer(wav.readframes(wav.getnframes()), dtype="<i2").copy()


def _check_flite_voice(voice: str) -> None:
    """flite quietly falls back to its default voice on an unknown name: refuse instead."""
    if Path(voice).is_file():
        return
    if shutil.which("flite") is None:
        raise SynthesisError("flite is not installed (scripts/bootstrap installs it)")
    listing = subprocess.run(["flite", "-lv"], capture_output=True, text=True, timeout=10)
    voices = listing.stdout.split(":", 1)[-1].split()
    if voice not in voices:
        raise SynthesisError(f"flite has no voice {voice!r} (it has: {', '.join(voices)})")


def _run(command: list[str]) -> None:
    if shutil.which(command[0]) is None:
        raise SynthesisError(f"{command[0]} is not installed (scripts/bootstrap installs it)")
    result = subprocess.run(command, capture_output=True, text=True, timeout=60)
    if result.returncode != 0:
        raise SynthesisError(
            f"{command[0]} failed with exit code {result.returncode}: {result.stderr.strip()}"
        )


def _silence(seconds: float) -> np.ndarray:
    return np.zeros(int(round(seconds * SAMPLE_RATE)), dtype="<i2")


def _write_wav(path: Path, samples: np.ndarray) -> None:
    with wave.open(str(path), "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(SAMPLE_RATE)
        wav.writeframes(samples.astype("<i2").tobytes())
