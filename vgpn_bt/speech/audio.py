"""Audio sources: the microphone, a WAV file, or PCM in memory, all as 16 kHz mono int16 chunks.

Every source is iterable and yields ``bytes`` chunks of little-endian int16 samples at
:data:`SAMPLE_RATE`, mono, ``chunk_samples`` samples each (the last chunk of a file may be
shorter). Anything else (any WAV rate, channel count or sample format) is converted as it is
read: a WAV file is streamed a block at a time, so an hour-long recording costs no more memory
than a short one.
"""

from __future__ import annotations

import logging
import math
import struct
import sys
import time
from abc import ABC, abstractmethod
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from fractions import Fraction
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


class AudioDeviceLost(AudioError):
    """A live device stopped giving audio (unplugged); the message names it and says how."""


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
        pieces = (self.pcm[offset : offset + step] for offset in range(0, len(self.pcm), step))
        return _paced(pieces) if self.realtime else pieces


class WavFileSource(AudioSource):
    """A WAV file of any rate, channel count and PCM/float sample format, streamed from disk.

    Only the header is read on construction; iterating reads, converts and yields the samples
    a block at a time (each iteration starts again at the beginning of the file).

    Args:
        path: the .wav file.
        chunk_samples: samples per yielded chunk.
        realtime: pace the chunks at the speed of real audio.

    Raises:
        AudioFormatError: not a readable WAV; the message names the file and the byte offset
            (also raised while iterating, when the file can no longer be read).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_samples: int = DEFAULT_CHUNK_SAMPLES,
        realtime: bool = False,
    ) -> None:
        self.path = Path(path)
        self.format = read_wav_format(self.path)
        self.chunk_samples = chunk_samples
        self.realtime = realtime
        self.name = str(self.path)

    @property
    def duration_s(self) -> float:
        """Length of the converted audio in seconds (from the header)."""
        return resampled_length(self.format.frames, self.format.rate) / SAMPLE_RATE

    @property
    def pcm(self) -> bytes:
        """The whole file as 16 kHz mono int16 (for short files: this holds it all in memory)."""
        return b"".join(self._converted())

    def chunks(self) -> Iterator[bytes]:
        pieces = _rechunk(self._converted(), self.chunk_samples * SAMPLE_BYTES)
        return _paced(pieces) if self.realtime else pieces

    def _converted(self) -> Iterator[bytes]:
        converter = Pcm16Converter(self.format.rate)
        for samples in self.format.blocks():
            yield converter.convert(samples)
        yield converter.flush()


class MicrophoneSource(AudioSource):
    """The default (or a named) input device through PortAudio (sounddevice.RawInputStream).

    A device that goes away (a read fails, or gives no samples) ends the iteration with
    :class:`AudioDeviceLost`, its stream released; :meth:`open` (or iterating again) reopens
    it once it is back. :meth:`close` is the owner's end of the stream: :attr:`closed` tells
    a reader not to reopen it.

    Args:
        device: a sounddevice device index or name; None for the default input.
        chunk_samples: samples per chunk (one blocking read).

    Raises:
        NoAudioDevice: on :meth:`open` when PortAudio is missing or has no input device, or the
            device cannot be opened (e.g. it is unplugged); the message lists what was found.
    """

    def __init__(
        self, *, device: int | str | None = None, chunk_samples: int = DEFAULT_CHUNK_SAMPLES
    ) -> None:
        self.device = device
        self.chunk_samples = chunk_samples
        self._stream = None
        self._closed = False

    @property
    def closed(self) -> bool:
        """True after :meth:`close` (until the next :meth:`open`): the stream was ended on
        purpose, not lost."""
        return self._closed

    def open(self) -> None:
        """Open the input stream (done on first iteration if not called)."""
        if self._stream is not None:
            return
        self._closed = False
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
            self._release()
            raise NoAudioDevice(
                f"cannot open input device {self.device!r} at 16 kHz mono: {error}; "
                f"{describe_devices()}"
            ) from error

    def chunks(self) -> Iterator[bytes]:
        self.open()
        while (stream := self._stream) is not None:
            try:
                data, overflowed = stream.read(self.chunk_samples)
            except Exception as error:  # PortAudioError: the device went away
                if self._stream is None:
                    return  # closed by its owner meanwhile
                self._release()
                raise AudioDeviceLost(f"input device {self.device!r} went away: {error}") \
                    from error
            if not len(data):  # a blocking read returns every frame asked for, if any
                self._release()
                raise AudioDeviceLost(f"input device {self.device!r} went away: a read gave "
                                      "no samples")
            if overflowed:
                logger.warning("microphone input overflowed: audio was dropped")
            yield bytes(data)

    def close(self) -> None:
        self._closed = True
        self._release()

    def _release(self) -> None:
        """Close the stream, if any (PortAudio aborts it first and ignores the errors of a
        device that is gone)."""
        stream, self._stream = self._stream, None
        if stream is not None:
            stream.close()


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


#: The sample rates a WAV file may have (Hz).
MIN_WAV_RATE = 1000
MAX_WAV_RATE = 768000
#: Seconds of a WAV file read at a time (blocks this long keep the resampling's matrix
#: products efficient; the memory they take is a few MB).
_BLOCK_S = 2.0
#: Bytes of a WAV file read at a time at most, whatever its header claims (768 kHz of 64
#: channels of 8 bytes would make 2 s 786 MB).
MAX_BLOCK_BYTES = 4 * 1024 * 1024
#: The fmt chunk's fields: the format tag, channels, rate, byte rate, block align, bits/sample.
_FMT_FIELDS = "<HHIIHH"
_FMT_BYTES = struct.calcsize(_FMT_FIELDS)
_BITS_OFFSET = 14  # bits per sample, within the fmt chunk's body


@dataclass(frozen=True)
class WavFormat:
    """Where a WAV file's samples are and how they are stored, from its header.

    Args:
        path: the file.
        tag: the sample format (1 integer PCM, 3 float; an extensible header's sub-format).
        channels: interleaved channels.
        rate: frames per second.
        bits: bits per sample (8, 16, 24, 32 or 64).
        data_offset: byte offset of the first sample.
        frames: whole frames in the data chunk (as far as the file holds it).
    """

    path: Path
    tag: int
    channels: int
    rate: int
    bits: int
    data_offset: int
    frames: int

    @property
    def frame_bytes(self) -> int:
        """Bytes per frame (the block align)."""
        return self.bits // 8 * self.channels

    def decode(self, raw: bytes) -> np.ndarray:
        """Whole frames of this format as float64 in [-1, 1], shape (n, channels)."""
        width = self.bits // 8
        if self.tag == _FORMAT_PCM and width == 1:
            samples = (np.frombuffer(raw, dtype=np.uint8).astype(np.float64) - 128.0) / 128.0
        elif self.tag == _FORMAT_PCM and width == 2:
            samples = np.frombuffer(raw, dtype="<i2").astype(np.float64) / 32768.0
        elif self.tag == _FORMAT_PCM and width == 3:
            triples = np.frombuffer(raw, dtype=np.uint8).reshape(-1, 3).astype(np.int32)
            values = triples[:, 0] | (triples[:, 1] << 8) | (triples[:, 2] << 16)
            values = np.where(values >= 1 << 23, values - (1 << 24), values)
            samples = values.astype(np.float64) / float(1 << 23)
        elif self.tag == _FORMAT_PCM and width == 4:
            samples = np.frombuffer(raw, dtype="<i4").astype(np.float64) / float(1 << 31)
        else:  # float, 4 or 8 bytes (read_wav_format refuses everything else)
            samples = np.frombuffer(raw, dtype="<f4" if width == 4 else "<f8").astype(np.float64)
        return samples.reshape(-1, self.channels)

    def blocks(self, seconds: float = _BLOCK_S) -> Iterator[np.ndarray]:
        """The samples, ``seconds`` (or :data:`MAX_BLOCK_BYTES`) at a time, as :meth:`decode`
        gives them.

        Raises:
            AudioFormatError: the file can no longer be read.
        """
        remaining = self.frames * self.frame_bytes
        frames = max(1, min(round(seconds * self.rate), MAX_BLOCK_BYTES // self.frame_bytes))
        block_bytes = frames * self.frame_bytes
        try:
            with self.path.open("rb") as file:
                file.seek(self.data_offset)
                while remaining > 0:
                    raw = file.read(min(remaining, block_bytes))
                    raw = raw[: len(raw) - len(raw) % self.frame_bytes]
                    if not raw:  # the file was cut short since its header was read
                        return
                    remaining -= len(raw)
                    yield self.decode(raw)
        except OSError as error:
            raise AudioFormatError(f"{self.path}: cannot read: {error.strerror}") from error


def read_wav_format(path: Path) -> WavFormat:
    """Read a RIFF/WAVE file's header (not its samples): integer PCM (8/16/24/32 bit) or float
    (32/64 bit), any channel count.

    Raises:
        AudioFormatError: names the file and the byte offset of the problem.
    """
    try:
        with path.open("rb") as file:
            size = file.seek(0, 2)
            file.seek(0)
            header = file.read(12)
            if len(header) < 12 or header[:4] != b"RIFF" or header[8:12] != b"WAVE":
                raise AudioFormatError(
                    f"{path}: not a WAV file (no RIFF/WAVE header at byte offset 0)"
                )
            fmt = data = None
            offset = 12
            while offset + 8 <= size:
                file.seek(offset)
                chunk_id, chunk_size = struct.unpack("<4sI", file.read(8))
                if chunk_id == b"fmt ":
                    fmt = (offset, chunk_size, file.read(min(chunk_size, 40)))
                elif chunk_id == b"data":
                    data = (offset, chunk_size)
                offset += 8 + chunk_size + (chunk_size & 1)
    except OSError as error:
        raise AudioFormatError(f"{path}: cannot read: {error.strerror}") from error
    if fmt is None:
        raise AudioFormatError(f"{path}: no fmt chunk")
    return _wav_format(path, size, fmt, data)


def _wav_format(
    path: Path, file_size: int, fmt: tuple[int, int, bytes], data: tuple[int, int] | None
) -> WavFormat:
    """Validate the fmt chunk (offset, declared size, body) and the data chunk (offset, size)."""
    fmt_offset, fmt_size, body = fmt
    where = f"{path}: fmt chunk at byte offset {fmt_offset}"
    if fmt_size < _FMT_BYTES:
        raise AudioFormatError(f"{where} is too short ({fmt_size} bytes, needs {_FMT_BYTES})")
    if len(body) < _FMT_BYTES:
        raise AudioFormatError(
            f"{where} is cut off: the file ends at byte offset {file_size}, "
            f"{_FMT_BYTES - len(body)} bytes into its {_FMT_BYTES} bytes of format"
        )
    tag, channels, rate, _, block_align, bits = struct.unpack_from(_FMT_FIELDS, body, 0)
    if tag == _FORMAT_EXTENSIBLE and len(body) >= 26:
        (tag,) = struct.unpack_from("<H", body, 24)  # first two bytes of the sub-format GUID
    if channels < 1 or not MIN_WAV_RATE <= rate <= MAX_WAV_RATE:
        raise AudioFormatError(
            f"{where}: {channels} channels at {rate} Hz (audio is 1 channel or more at "
            f"{MIN_WAV_RATE}..{MAX_WAV_RATE} Hz)"
        )
    if bits == 0 or bits % 8:
        raise AudioFormatError(
            f"{where}: bits per sample (byte offset {fmt_offset + 8 + _BITS_OFFSET}) is {bits}, "
            "not a whole number of bytes"
        )
    width = bits // 8
    if block_align != width * channels:
        raise AudioFormatError(
            f"{where}: block align {block_align} does not fit {channels} channels of {bits} bits"
        )
    if not (tag == _FORMAT_PCM and width <= 4 or tag == _FORMAT_FLOAT and width in (4, 8)):
        raise AudioFormatError(
            f"{where}: format tag {tag} with {bits} bits is not supported (use PCM or float WAV)"
        )
    if data is None:
        raise AudioFormatError(f"{path}: no data chunk")
    data_offset, data_size = data
    held = min(data_size, max(0, file_size - data_offset - 8))
    if held % block_align:
        logger.warning("%s: data chunk ends with a partial frame; ignored", path)
    if held < data_size:
        logger.warning("%s: data chunk at byte offset %d is cut off at the end of the file",
                       path, data_offset)
    frames = held // block_align
    if not frames:
        raise AudioFormatError(f"{path}: data chunk at byte offset {data_offset} has no samples")
    return WavFormat(path=path, tag=tag, channels=channels, rate=rate, bits=bits,
                     data_offset=data_offset + 8, frames=frames)


def read_wav(path: Path) -> tuple[np.ndarray, int]:
    """Read a whole WAV file at its own rate (for short files such as the robot's prompts).

    Returns:
        (samples as float64 in [-1, 1], shape (n, channels); sample rate in Hz).

    Raises:
        AudioFormatError: names the file and the byte offset of the problem.
    """
    wav = read_wav_format(path)
    return np.concatenate(list(wav.blocks())), wav.rate


# ---- conversion to 16 kHz mono int16 --------------------------------------------------------

#: The resampling filter: zero crossings of the sinc on each side, its cutoff as a fraction of
#: the lower Nyquist frequency, and the Kaiser window's beta (about 80 dB stop-band). Against an
#: ideal (FFT) resampler the output differs by under -50 dB up to 7.5 kHz, above the
#: recogniser's highest filter (6.8 kHz).
_ZERO_CROSSINGS = 64
_ROLLOFF = 0.97
_KAISER_BETA = 8.0
#: The terms of the resampling ratio are kept this small, so that the filter matrix stays a few
#: MB whatever rate a header gives (every common rate is exact; others are off by < 0.1 %).
_MAX_RATIO_TERM = 1000


def resampling_ratio(sample_rate: int) -> tuple[int, int]:
    """16 kHz / ``sample_rate`` as (up, down), each at most :data:`_MAX_RATIO_TERM`."""
    exact = Fraction(SAMPLE_RATE, sample_rate)
    limit = _MAX_RATIO_TERM
    ratio = exact.limit_denominator(limit)
    while ratio.numerator > _MAX_RATIO_TERM:
        limit = max(1, limit * _MAX_RATIO_TERM // ratio.numerator)
        ratio = exact.limit_denominator(limit)
    return ratio.numerator, ratio.denominator


def resampled_length(frames: int, sample_rate: int) -> int:
    """How many 16 kHz samples ``frames`` samples at ``sample_rate`` become."""
    if sample_rate == SAMPLE_RATE or not frames:
        return frames
    up, down = resampling_ratio(sample_rate)
    return max(1, round(frames * up / down))


class Pcm16Converter:
    """Float samples at any rate -> 16 kHz mono int16 bytes, one block at a time.

    Mixes to mono, resamples (band-limited: a Kaiser-windowed sinc, applied polyphase) and
    encodes; the output does not depend on how the input is split into blocks. At 16 kHz the
    samples pass through unfiltered.

    Args:
        sample_rate: the input's rate in Hz.
    """

    def __init__(self, sample_rate: int) -> None:
        self.sample_rate = sample_rate
        self._frames_in = 0
        self._produced = 0
        if sample_rate == SAMPLE_RATE:
            return
        up, down = resampling_ratio(sample_rate)
        cutoff = 0.5 * min(1.0, up / down) * _ROLLOFF  # cycles per input sample
        half = math.ceil(_ZERO_CROSSINGS / (2.0 * cutoff))  # taps on each side
        # Output n sits at input time n * down / up; its taps start half - 1 samples before
        # floor(n * down / up). A row of the product below is `group` steps of `down` input
        # samples, i.e. group * up outputs, so that one matrix product does a whole block.
        group = max(1, math.ceil(2 * half / down))
        outputs = np.arange(group * up)
        starts = outputs * down // up
        phases = outputs * down % up
        width = int(starts[-1]) + 2 * half
        taps = np.arange(2 * half)
        t = phases[:, None] / up + (half - 1) - taps[None, :]  # output time - tap time
        kernel = 2.0 * cutoff * np.sinc(2.0 * cutoff * t)
        kernel *= np.i0(_KAISER_BETA * np.sqrt(np.clip(1.0 - (t / half) ** 2, 0.0, None)))
        kernel /= kernel.sum(axis=1, keepdims=True)  # unit gain at DC for every phase
        self._matrix = np.zeros((width, outputs.size))
        for column, (start, row) in enumerate(zip(starts, kernel, strict=True)):
            self._matrix[start : start + 2 * half, column] = row
        self._up, self._down, self._stride = up, down, group * down
        self._history = np.zeros(half - 1)  # before the first sample: silence

    def convert(self, samples: np.ndarray) -> bytes:
        """The output the next block of ``samples`` (shape (n,) or (n, channels)) completes."""
        mono = samples.mean(axis=1) if samples.ndim == 2 else samples
        self._frames_in += mono.size
        if self.sample_rate == SAMPLE_RATE:
            return _encode(mono)
        self._history = np.concatenate([self._history, mono])
        out = self._filtered()
        self._produced += out.size
        return _encode(out)

    def flush(self) -> bytes:
        """The rest of the output once the input has ended (silence after the last sample)."""
        if self.sample_rate == SAMPLE_RATE:
            return b""
        total = resampled_length(self._frames_in, self.sample_rate)
        self._history = np.concatenate([self._history, np.zeros(self._matrix.shape[0])])
        tail = self._filtered()[: max(0, total - self._produced)]
        self._produced += tail.size
        return _encode(tail)

    def _filtered(self) -> np.ndarray:
        """Every output whose taps the history holds; the history keeps what later ones need."""
        width = self._matrix.shape[0]
        rows = (self._history.size - width) // self._stride + 1
        if rows <= 0:
            return np.zeros(0)
        windows = np.lib.stride_tricks.sliding_window_view(self._history, width)[
            : (rows - 1) * self._stride + 1 : self._stride
        ]
        out = (np.ascontiguousarray(windows) @ self._matrix).ravel()  # BLAS wants rows apart
        self._history = self._history[rows * self._stride :]
        return out


def to_pcm16(samples: np.ndarray, *, sample_rate: int) -> bytes:
    """Mix to mono, resample to 16 kHz and encode as int16 little-endian, all at once.

    Args:
        samples: float samples in [-1, 1], shape (n,) or (n, channels).
        sample_rate: their rate in Hz.
    """
    converter = Pcm16Converter(sample_rate)
    return converter.convert(samples) + converter.flush()


def _encode(mono: np.ndarray) -> bytes:
    clipped = np.clip(np.round(mono * 32768.0), -32768, 32767)
    return clipped.astype("<i2").tobytes()


def _rechunk(pieces: Iterable[bytes], size: int) -> Iterator[bytes]:
    """Byte strings of any length -> ``size``-byte chunks (the last one may be shorter)."""
    pending = b""
    for piece in pieces:
        pending += piece
        whole = len(pending) - len(pending) % size
        for offset in range(0, whole, size):
            yield pending[offset : offset + size]
        pending = pending[whole:]
    if pending:
        yield pending


def _paced(chunks: Iterable[bytes]) -> Iterator[bytes]:
    """Yield 16 kHz int16 chunks no faster than real audio would arrive."""
    started = time.monotonic()
    sent = 0
    for chunk in chunks:
        due = started + sent / (SAMPLE_BYTES * SAMPLE_RATE)
        time.sleep(max(0.0, due - time.monotonic()))
        sent += len(chunk)
        yield chunk
