"""Audio sources: the microphone, a WAV file, or PCM in memory, all as 16 kHz mono int16 chunks.

Every source is iterable and yields ``bytes`` chunks of little-endian int16 samples at
:data:`SAMPLE_RATE`, mono, ``chunk_samples`` samples each (the last chunk of a file may be
shorter). Anything else (any WAV rate, channel count or sample format) is converted on loading.
"""

from __future__ import annotations

import logging
import struct
import sys
import time
from abc import ABC, abstractmethod
from collections.abc import Iterator
from pathlib import Path

import numpy as np

SAMPLE_RATE = 16000
SAMPLE_BYTES = 2
DEFAULT_CHUNK_SAMPLES = 512  # 32 ms

_FORMAT_PCM = 1
_FORMAT_FLOAT = 3
_FORMAT_EXTENSIBLE = 0xFFFE

logger = logging.getLogger(__name__)


class AudioError(Exception):
    """Base class of audio source errors."""


class AudioFormatError(AudioError):
    """A file or buffer that is not audio we can read; the message names it and where."""


class NoAudioDevice(AudioError):
    """No usable sound device; the message says what was found."""


class AudioSource(ABC):
    """Something that yields 16 kHz mono int16 chunks.

    Iterating a source starts (or, for a live device, continues) its stream; sources are context
    managers that release their device or file on exit.
    """

    sample_rate: int = SAMPLE_RATE

    @abstractmethod
    def chunks(self) -> Iterator[bytes]:
        """Yield chunks of int16 little-endian mono samples at :data:`SAMPLE_RATE`."""

    def __iter__(self) -> Iterator[bytes]:
        return self.chunks()

    def close(self) -> None:  # noqa: B027 - in-memory sources hold nothing to release
        """Release the device or buffer (a no-op for in-memory sources)."""

    def __enter__(self) -> AudioSource:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


class PcmSource(AudioSource):
    """PCM samples in memory (or a headerless .raw file), converted to 16 kHz mono.

    Args:
        pcm: int16 little-endian samples, interleaved when ``channels`` > 1.
        sample_rate: the rate of ``pcm`` in Hz.
        channels: interleaved channel count of ``pcm``.
        chunk_samples: samples per yielded chunk.
        realtime: pace the chunks at the speed of real audio (for live-like runs).

    Raises:
        AudioFormatError: a byte count that is not whole frames.
    """

    def __init__(
        self,
        pcm: bytes,
        *,
        sample_rate: int = SAMPLE_RATE,
        channels: int = 1,
        chunk_samples: int = DEFAULT_CHUNK_SAMPLES,
        realtime: bool = False,
        name: str = "PCM buffer",
    ) -> None:
        frame = SAMPLE_BYTES * channels
        if len(pcm) % frame:
            raise AudioFormatError(
                f"{name}: {len(pcm)} bytes is not a whole number of {channels}-channel int16 "
                f"frames; the last frame is cut at byte offset {len(pcm) - len(pcm) % frame}"
            )
        samples = np.frombuffer(pcm, dtype="<i2").astype(np.float64) / 32768.0
        self.pcm = to_pcm16(samples.reshape(-1, channels), sample_rate=sample_rate)
        self.chunk_samples = chunk_samples
        self.realtime = realtime
        self.name = name

    @classmethod
    def from_raw_file(cls, path: str | Path, **options: object) -> PcmSource:
        """A headerless int16 file such as pocketsphinx-testdata's ``goforward.raw``."""
        path = Path(path)
        try:
            data = path.read_bytes()
        except OSError as error:
            raise AudioFormatError(f"{path}: cannot read: {error.strerror}") from error
        return cls(data, name=str(path), **options)  # type: ignore[arg-type]

    @property
    def duration_s(self) -> float:
        """Length of the audio in seconds."""
        return len(self.pcm) / (SAMPLE_BYTES * SAMPLE_RATE)

    def chunks(self) -> Iterator[bytes]:
        step = self.chunk_samples * SAMPLE_BYTES
        started = time.monotonic()
        for offset in range(0, len(self.pcm), step):
            if self.realtime:
                due = started + offset / (SAMPLE_BYTES * SAMPLE_RATE)
                time.sleep(max(0.0, due - time.monotonic()))
            yield self.pcm[offset : offset + step]


class WavFileSource(PcmSource):
    """A WAV file of any rate, channel count and PCM/float sample format.

    Args:
        path: the .wav file.
        chunk_samples: samples per yielded chunk.
        realtime: pace the chunks at the speed of real audio.

    Raises:
        AudioFormatError: not a readable WAV; the message names the file and the byte offset.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_samples: int = DEFAULT_CHUNK_SAMPLES,
        realtime: bool = False,
    ) -> None:
        self.path = Path(path)
        samples, rate = read_wav(self.path)
        AudioSource.__init__(self)
        self.pcm = to_pcm16(samples, sample_rate=rate)
        self.chunk_samples = chunk_samples
        self.realtime = realtime
        self.name = str(self.path)


class MicrophoneSource(AudioSource):
    """The default (or a named) input device through PortAudio (sounddevice.RawInputStream).

    Args:
        device: a sounddevice device index or name; None for the default input.
        chunk_samples: samples per chunk (one blocking read).

    Raises:
        NoAudioDevice: on :meth:`open` when PortAudio is missing or has no input device; the
            message lists what was found.
    """

    def __init__(
        self, *, device: int | str | None = None, chunk_samples: int = DEFAULT_CHUNK_SAMPLES
    ) -> None:
        self.device = device
        self.chunk_samples = chunk_samples
        self._stream = None

    def open(self) -> None:
        """Open the input stream (done on first iteration if not called)."""
        if self._stream is not None:
            return
        sounddevice = _import_sounddevice()
        inputs = input_devices()
        if not inputs:
            raise NoAudioDevice(f"no sound input device: {describe_devices()}")
        try:
            self._stream = sounddevice.RawInputStream(
                samplerate=SAMPLE_RATE,
                channels=1,
                dtype="int16",
                blocksize=self.chunk_samples,
                device=self.device,
            )
            self._stream.start()
        except Exception as error:  # PortAudioError, ValueError for a bad device name
            self._stream = None
            raise NoAudioDevice(
                f"cannot open input device {self.device!r} at 16 kHz mono: {error}; "
                f"{describe_devices()}"
            ) from error

    def chunks(self) -> Iterator[bytes]:
        self.open()
        while self._stream is not None:
            data, overflowed = self._stream.read(self.chunk_samples)
            if overflowed:
                logger.warning("microphone input overflowed: audio was dropped")
            yield bytes(data)

    def close(self) -> None:
        if self._stream is not None:
            self._stream.stop()
            self._stream.close()
            self._stream = None


def _import_sounddevice():  # noqa: ANN202 - the module
    try:
        import sounddevice
    except OSError as error:  # the Linux wheel needs the system PortAudio (libportaudio2)
        raise NoAudioDevice(f"sounddevice cannot load PortAudio ({error})") from error
    return sounddevice


def _all_devices() -> list[dict]:
    sounddevice = _import_sounddevice()
    try:
        return [dict(d) for d in sounddevice.query_devices()]
    except Exception as error:  # PortAudioError when the host API fails to initialise
        raise NoAudioDevice(f"PortAudio cannot list devices ({error})") from error


def input_devices() -> list[dict]:
    """PortAudio devices with at least one input channel."""
    return [d for d in _all_devices() if d.get("max_input_channels", 0) > 0]


def output_devices() -> list[dict]:
    """PortAudio devices with at least one output channel."""
    return [d for d in _all_devices() if d.get("max_output_channels", 0) > 0]


def describe_devices() -> str:
    """What PortAudio found, for error messages and ``vgpn doctor``."""
    try:
        devices = _all_devices()
    except NoAudioDevice as error:
        return str(error)
    if not devices:
        return "PortAudio found no sound devices at all" + (
            " (is there a /dev/snd?)" if sys.platform.startswith("linux") else ""
        )
    listed = "; ".join(
        f"{d.get('name')!r} in={d.get('max_input_channels')} out={d.get('max_output_channels')}"
        for d in devices
    )
    return f"PortAudio found {len(devices)} device(s): {listed}"


# ---- WAV reading and conversion --------------------------------------------------------------


def read_wav(path: Path) -> tuple[np.ndarray, int]:
    """Read a RIFF/WAVE file: integer PCM (8/16/24/32 bit) or float (32/64 bit), any channels.

    Returns:
        (samples as float64 in [-1, 1], shape (n, channels); sample rate in Hz).

    Raises:
        AudioFormatError: names the file and the byte offset of the problem.
    """
    try:
        data = path.read_bytes()
    except OSError as error:
        raise AudioFormatError(f"{path}: cannot read: {error.strerror}") from error
    if len(data) < 12 or data[:4] != b"RIFF" or data[8:12] != b"WAVE":
        raise AudioFormatError(f"{path}: not a WAV file (no RIFF/WAVE header at byte offset 0)")
    fmt = None
    payload = None
    offset = 12
    while offset + 8 <= len(data):
        chunk_id = data[offset : offset + 4]
        (size,) = struct.unpack_from("<I", data, offset + 4)
        body = data[offset + 8 : offset + 8 + size]
        if chunk_id == b"fmt ":
            if size < 16:
                raise AudioFormatError(f"{path}: fmt chunk at byte offset {offset} is too short")
            fmt = (offset, *struct.unpack_from("<HHIIHH", body, 0), body)
        elif chunk_id == b"data":
            payload = (offset, body)
        offset += 8 + size + (size & 1)
    if fmt is None:
        raise AudioFormatError(f"{path}: no fmt chunk")
    if payload is None:
        raise AudioFormatError(f"{path}: no data chunk")
    fmt_offset, tag, channels, rate, _, block_align, bits, fmt_body = fmt
    if tag == _FORMAT_EXTENSIBLE and len(fmt_body) >= 26:
        (tag,) = struct.unpack_from("<H", fmt_body, 24)  # first two bytes of the sub-format GUID
    if channels < 1 or rate < 1000:
        raise AudioFormatError(
            f"{path}: fmt chunk at byte offset {fmt_offset}: {channels} channels at {rate} Hz"
        )
    data_offset, body = payload
    width = bits // 8
    if block_align != width * channels or bits % 8:
        raise AudioFormatError(
            f"{path}: fmt chunk at byte offset {fmt_offset}: block align {block_align} does not "
            f"fit {channels} channels of {bits} bits"
        )
    usable = len(body) - len(body) % block_align
    if usable != len(body):
        logger.warning("%s: data chunk ends with a partial frame; ignored", path)
    raw = body[:usable]
    if tag == _FORMAT_PCM and width == 1:
        samples = (np.frombuffer(raw, dtype=np.uint8).astype(np.float64) - 128.0) / 128.0
    elif tag == _FORMAT_PCM and width == 2:
        samples = np.frombuffer(raw, dtype="<i2").astype(np.float64) / 32768.0
    elif tag == _FORMAT_PCM and width == 3:
        triples = np.frombuffer(raw, dtype=np.uint8).reshape(-1, 3).astype(np.int32)
        values = triples[:, 0] | (triples[:, 1] << 8) | (triples[:, 2] << 16)
        values = np.where(values >= 1 << 23, values - (1 << 24), values)
        samples = values.astype(np.float64) / float(1 << 23)
    elif tag == _FORMAT_PCM and width == 4:
        samples = np.frombuffer(raw, dtype="<i4").astype(np.float64) / float(1 << 31)
    elif tag == _FORMAT_FLOAT and width in (4, 8):
        samples = np.frombuffer(raw, dtype="<f4" if width == 4 else "<f8").astype(np.float64)
    else:
        raise AudioFormatError(
            f"{path}: fmt chunk at byte offset {fmt_offset}: format tag {tag} with {bits} bits "
            "is not supported (use PCM or float WAV)"
        )
    if not samples.size:
        raise AudioFormatError(f"{path}: data chunk at byte offset {data_offset} has no samples")
    return samples.reshape(-1, channels), rate


def to_pcm16(samples: np.ndarray, *, sample_rate: int) -> bytes:
    """Mix to mono, resample to 16 kHz (band-limited, FFT) and encode as int16 little-endian.

    Args:
        samples: float samples in [-1, 1], shape (n,) or (n, channels).
        sample_rate: their rate in Hz.
    """
    mono = samples.mean(axis=1) if samples.ndim == 2 else samples
    if sample_rate != SAMPLE_RATE and mono.size:
        n_out = max(1, round(mono.size * SAMPLE_RATE / sample_rate))
        spectrum = np.fft.rfft(mono)
        bins = n_out // 2 + 1
        if bins <= spectrum.size:
            spectrum = spectrum[:bins]
        else:
            spectrum = np.concatenate([spectrum, np.zeros(bins - spectrum.size, complex)])
        mono = np.fft.irfft(spectrum, n_out) * (n_out / mono.size)
    clipped = np.clip(np.round(mono * 32768.0), -32768, 32767)
    return clipped.astype("<i2").tobytes()
