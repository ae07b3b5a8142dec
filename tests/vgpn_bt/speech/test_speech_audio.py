"""Audio sources: WAV of any rate, width and channel count to 16 kHz mono; PCM; no device."""

from __future__ import annotations

import struct
import tracemalloc
import wave

import numpy as np
import pytest

from vgpn_bt.speech.audio import (
    MAX_BLOCK_BYTES,
    SAMPLE_RATE,
    AudioFormatError,
    MicrophoneSource,
    NoAudioDevice,
    PcmSource,
    WavFileSource,
    input_devices,
    read_wav_format,
    to_pcm16,
)


def _tone(rate: int, seconds: float = 0.5, freq: float = 440.0) -> np.ndarray:
    t = np.arange(int(rate * seconds)) / rate
    return 0.5 * np.sin(2 * np.pi * freq * t)


def _write_wav(path, samples: np.ndarray, *, rate: int, width: int, channels: int) -> None:
    frames = np.repeat(samples[:, None], channels, axis=1)
    if width == 1:
        data = np.round(frames * 127 + 128).astype(np.uint8).tobytes()
    elif width == 2:
        data = np.round(frames * 32767).astype("<i2").tobytes()
    elif width == 3:
        ints = np.round(frames * (2**23 - 1)).astype("<i4").reshape(-1)
        data = b"".join(int(v).to_bytes(3, "little", signed=True) for v in ints)
    else:
        data = np.round(frames * (2**31 - 1)).astype("<i4").tobytes()
    with wave.open(str(path), "wb") as out:
        out.setnchannels(channels)
        out.setsampwidth(width)
        out.setframerate(rate)
        out.writeframes(data)


def _dominant_hz(pcm: bytes) -> float:
    samples = np.frombuffer(pcm, dtype="<i2").astype(float)
    spectrum = np.abs(np.fft.rfft(samples))
    return float(np.argmax(spectrum) * SAMPLE_RATE / samples.size)


@pytest.mark.parametrize(
    ("rate", "width", "channels"),
    [(16000, 2, 1), (44100, 2, 2), (22050, 2, 1), (8000, 1, 1), (48000, 3, 2), (32000, 4, 1),
     (44101, 2, 1)],  # a rate with no small ratio to 16 kHz
)
def test_any_wav_becomes_16k_mono_int16(tmp_path, rate, width, channels):
    path = tmp_path / "tone.wav"
    _write_wav(path, _tone(rate), rate=rate, width=width, channels=channels)

    source = WavFileSource(path)

    assert source.duration_s == pytest.approx(0.5, abs=0.002)
    assert _dominant_hz(source.pcm) == pytest.approx(440.0, abs=4.0)
    peak = np.abs(np.frombuffer(source.pcm, dtype="<i2")).max()
    assert 0.45 * 32768 < peak < 0.56 * 32768


def test_float_wav_is_read(tmp_path):
    samples = _tone(16000).astype("<f4")
    fmt = struct.pack("<HHIIHH", 3, 1, 16000, 16000 * 4, 4, 32)
    data = samples.tobytes()
    body = b"WAVE" + b"fmt " + struct.pack("<I", 16) + fmt + b"data"
    body += struct.pack("<I", len(data)) + data
    path = tmp_path / "float.wav"
    path.write_bytes(b"RIFF" + struct.pack("<I", len(body)) + body)

    assert _dominant_hz(WavFileSource(path).pcm) == pytest.approx(440.0, abs=4.0)


def _riff(*chunks: bytes) -> bytes:
    body = b"WAVE" + b"".join(chunks)
    return b"RIFF" + struct.pack("<I", len(body)) + body


def _chunk(chunk_id: bytes, body: bytes, *, declared: int | None = None) -> bytes:
    return chunk_id + struct.pack("<I", len(body) if declared is None else declared) + body


def test_a_fmt_chunk_cut_off_by_the_end_of_the_file_names_its_offset(tmp_path):
    path = tmp_path / "cut.wav"
    path.write_bytes(_riff(_chunk(b"fmt ", struct.pack("<HHI", 1, 1, 16000), declared=16)))

    with pytest.raises(AudioFormatError, match=r"cut\.wav: fmt chunk at byte offset 12 is cut off"):
        WavFileSource(path)


def test_zero_bits_per_sample_names_the_field(tmp_path):
    fmt = struct.pack("<HHIIHH", 1, 1, 16000, 0, 0, 0)
    path = tmp_path / "zero.wav"
    path.write_bytes(_riff(_chunk(b"fmt ", fmt), _chunk(b"data", bytes(4))))

    with pytest.raises(AudioFormatError, match=r"bits per sample \(byte offset 34\) is 0"):
        WavFileSource(path)


def test_a_long_wav_streams_in_little_memory(tmp_path):
    # Two minutes at 48 kHz stereo: 23 MB of int16, 92 MB as float64 if it were loaded whole.
    path = tmp_path / "long.wav"
    with wave.open(str(path), "wb") as out:
        out.setnchannels(2)
        out.setsampwidth(2)
        out.setframerate(48000)
        for _ in range(120):
            out.writeframes(bytes(48000 * 4))

    tracemalloc.start()
    try:
        source = WavFileSource(path)
        samples = sum(len(chunk) for chunk in source) // 2
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()

    assert samples == 120 * SAMPLE_RATE == round(source.duration_s * SAMPLE_RATE)
    assert peak < 16e6


def test_a_block_is_capped_in_bytes_whatever_the_header_claims(tmp_path):
    # 768 kHz, 64 channels of 8-byte floats: "2 s" would be 786 MB read at once.
    channels, width, rate = 64, 8, 768000
    data_size = 3 * MAX_BLOCK_BYTES
    fmt = struct.pack("<HHIIHH", 3, channels, rate, rate * channels * width, channels * width, 64)
    path = tmp_path / "wide.wav"
    path.write_bytes(_riff(_chunk(b"fmt ", fmt), _chunk(b"data", b"", declared=data_size)))
    with path.open("r+b") as file:
        file.truncate(file.seek(0, 2) + data_size)  # zeros, sparse on disk

    blocks = [len(block) * channels * width for block in read_wav_format(path).blocks()]

    assert max(blocks) <= MAX_BLOCK_BYTES
    assert sum(blocks) == data_size


def test_streaming_gives_what_converting_the_whole_file_gives(tmp_path):
    # Several read blocks long, at a rate that needs resampling.
    noise = np.random.default_rng(3).uniform(-0.5, 0.5, size=(44100 * 5 + 17, 2))
    path = tmp_path / "noise.wav"
    with wave.open(str(path), "wb") as out:
        out.setnchannels(2)
        out.setsampwidth(2)
        out.setframerate(44100)
        out.writeframes(np.round(noise * 32768).astype("<i2").tobytes())
    stored = np.round(noise * 32768) / 32768

    streamed = b"".join(WavFileSource(path, chunk_samples=1000))

    assert streamed == to_pcm16(stored, sample_rate=44100)
    assert len(streamed) == 2 * round(WavFileSource(path).duration_s * SAMPLE_RATE)


def test_chunks_are_fixed_size_and_cover_everything(tmp_path):
    pcm = np.arange(1000, dtype="<i2").tobytes()
    chunks = list(PcmSource(pcm, chunk_samples=300))

    assert [len(c) for c in chunks] == [600, 600, 600, 200]
    assert b"".join(chunks) == pcm


def test_pcm_at_another_rate_is_resampled():
    pcm = (np.round(_tone(8000) * 32767)).astype("<i2").tobytes()
    source = PcmSource(pcm, sample_rate=8000)

    assert source.duration_s == pytest.approx(0.5, abs=0.002)
    assert _dominant_hz(source.pcm) == pytest.approx(440.0, abs=4.0)


def test_pcm_with_a_cut_frame_names_the_offset():
    with pytest.raises(AudioFormatError, match="byte offset 1000"):
        PcmSource(bytes(1001), name="buffer")


def test_not_a_wav_names_the_file(tmp_path):
    path = tmp_path / "notes.wav"
    path.write_text("hello")

    with pytest.raises(AudioFormatError, match=r"notes\.wav.*byte offset 0"):
        WavFileSource(path)


def test_missing_wav_is_a_format_error(tmp_path):
    with pytest.raises(AudioFormatError, match="cannot read"):
        WavFileSource(tmp_path / "absent.wav")


def test_compressed_wav_is_refused_with_the_fmt_offset(tmp_path):
    fmt = struct.pack("<HHIIHH", 2, 1, 16000, 8000, 2, 16)  # MS ADPCM tag
    body = b"WAVE" + b"fmt " + struct.pack("<I", 16) + fmt + b"data" + struct.pack("<I", 4)
    path = tmp_path / "adpcm.wav"
    path.write_bytes(b"RIFF" + struct.pack("<I", len(body) + 4) + body + bytes(4))

    with pytest.raises(AudioFormatError, match="byte offset 12.*format tag 2"):
        WavFileSource(path)


@pytest.mark.skipif(bool(input_devices()), reason="this machine has a sound input device")
def test_no_microphone_says_what_was_found():
    source = MicrophoneSource()

    with pytest.raises(NoAudioDevice, match="no sound input device: PortAudio found"):
        next(iter(source))
