"""Synthetic speech for tests and benchmarks: flite and espeak-ng voices, silence, white noise.

Real engines, real audio: the voice sets the speech path is measured with (reference/speech-nlu.md
§1). Every function returns 16 kHz mono int16 PCM bytes.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vgpn_bt.speech.audio import SAMPLE_RATE, WavFileSource


class SynthesisFailed(RuntimeError):
    """The speech engine is missing or wrote no audio."""


@dataclass(frozen=True)
class Voice:
    """A synthetic voice.

    Args:
        name: a label ("flite-slt").
        engine: "flite" or "espeak-ng".
        voice: the engine's voice name.
        rate_wpm: espeak-ng's speaking rate (ignored by flite).
    """

    name: str
    engine: str
    voice: str
    rate_wpm: int = 160


FLITE_SLT = Voice("flite-slt", "flite", "slt")
FLITE_RMS = Voice("flite-rms", "flite", "rms")
ESPEAK = Voice("espeak-ng", "espeak-ng", "en-us", 160)
ESPEAK_KLATT = Voice("espeak-ng-klatt", "espeak-ng", "en-us+klatt", 140)


def synthesize(text: str, voice: Voice) -> bytes:
    """Speak ``text`` with ``voice``.

    Raises:
        SynthesisFailed: the engine is not installed or produced nothing.
    """
    if shutil.which(voice.engine) is None:
        raise SynthesisFailed(f"{voice.engine} is not installed")
    with tempfile.TemporaryDirectory(prefix="vgpn-synth-") as folder:
        path = Path(folder) / "speech.wav"
        if voice.engine == "flite":
            command = ["flite", "-voice", voice.voice, "-t", text, "-o", str(path)]
        else:
            command = ["espeak-ng", "-v", voice.voice, "-s", str(voice.rate_wpm), "-w", str(path)]
            command += ["--", text]
        result = subprocess.run(command, capture_output=True, text=True, check=False)
        if result.returncode != 0 or not path.exists() or path.stat().st_size <= 44:
            raise SynthesisFailed(
                f"{voice.name} could not say {text!r}: {result.stderr.strip() or 'no audio'}"
            )
        return WavFileSource(path).pcm


def silence(seconds: float) -> bytes:
    """Digital silence."""
    return bytes(2 * int(round(seconds * SAMPLE_RATE)))


def speech_bounds(pcm: bytes, *, threshold: float = 0.05) -> tuple[float, float]:
    """(first, last) time in seconds where 10 ms frames exceed ``threshold`` of the peak RMS."""
    samples = np.frombuffer(pcm, dtype="<i2").astype(np.float64)
    frame = SAMPLE_RATE // 100
    count = samples.size // frame
    rms = np.sqrt((samples[: count * frame].reshape(count, frame) ** 2).mean(axis=1))
    active = np.flatnonzero(rms > threshold * rms.max())
    if not active.size:
        return 0.0, 0.0
    return active[0] / 100.0, (active[-1] + 1) / 100.0


def add_white_noise(pcm: bytes, *, snr_db: float, seed: int = 0) -> bytes:
    """Add Gaussian white noise at ``snr_db`` relative to the speech-active samples' power."""
    samples = np.frombuffer(pcm, dtype="<i2").astype(np.float64)
    start, end = speech_bounds(pcm)
    active = samples[int(start * SAMPLE_RATE) : int(end * SAMPLE_RATE)]
    power = float((active**2).mean()) if active.size else float((samples**2).mean())
    noise = np.random.default_rng(seed).normal(
        0.0, np.sqrt(power / 10 ** (snr_db / 10)), samples.size
    )
    return np.clip(np.round(samples + noise), -32768, 32767).astype("<i2").tobytes()
