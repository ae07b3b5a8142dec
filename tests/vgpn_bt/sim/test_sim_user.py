"""The simulated user's WAVs: format, silence layout, cache."""

from __future__ import annotations

import shutil
import wave

import numpy as np
import pytest

from vgpn_bt.sim.user import SAMPLE_RATE, SimUser, SynthesisError


def samples(path) -> tuple[wave.Wave_read, np.ndarray]:
    with wave.open(str(path), "rb") as wav:
        data = np.frombuffer(wav.readframes(wav.getnframes()), dtype="<i2")
        return (wav.getnchannels(), wav.getsampwidth(), wav.getframerate()), data


@pytest.mark.parametrize("engine", ["flite", "espeak-ng"])
def test_the_wav_is_16k_mono_int16_with_silence_around_the_speech(tmp_path, engine):
    if shutil.which(engine) is None:
        pytest.skip(f"{engine} not installed")
    user = SimUser(cache_dir=tmp_path, engine=engine)
    path = user.synthesize("go to that chair")
    (channels, width, rate), data = samples(path)
    assert (channels, width, rate) == (1, 2, SAMPLE_RATE)
    lead, trail = int(user.lead_silence_s * rate), int(user.trail_silence_s * rate)
    assert not data[:lead].any() and not data[-trail:].any()
    speech = data[lead:-trail]
    assert np.abs(speech).max() > 1000
    # The wake phrase and the command are separate, with the gap between them.
    quiet = np.convolve(np.abs(speech.astype(int)) < 50, np.ones(int(0.3 * rate)), "valid")
    assert quiet.max() >= int(0.3 * rate)
    assert user.utterance("go to that chair") == "hey robot, go to that chair"


def test_wavs_are_cached_by_text_and_chunks_rebuild_the_pcm(tmp_path):
    user = SimUser(cache_dir=tmp_path)
    first = user.synthesize("turn left")
    stamp = first.stat().st_mtime_ns
    assert user.synthesize("turn left") == first and first.stat().st_mtime_ns == stamp
    assert user.synthesize("turn right") != first
    assert SimUser(cache_dir=tmp_path, voice="rms").synthesize("turn left") != first
    chunks = list(user.chunks("turn left", chunk_samples=480))
    assert all(len(c) == 960 for c in chunks[:-1])
    assert b"".join(chunks) == user.pcm("turn left")


def test_a_missing_voice_is_a_clear_error(tmp_path):
    user = SimUser(cache_dir=tmp_path, engine="flite", voice="no_such_voice")
    with pytest.raises(SynthesisError, match="flite"):
        user.synthesize("hello")
    with pytest.raises(ValueError, match="engine"):
        SimUser(engine="festival")
