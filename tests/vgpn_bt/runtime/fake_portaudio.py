"""A stand-in for the ``sounddevice`` module (PortAudio) with one USB microphone that can be
unplugged and plugged back, for the real :class:`~vgpn_bt.speech.audio.MicrophoneSource`.

It behaves as PortAudio does on ALSA: the device list is the one PortAudio found when it
started (an unplugged device is still listed), opening the device fails while it is unplugged,
a read blocked on it fails when it goes (``lost_read="raise"``, PortAudio's "Unanticipated host
error") or gives no samples (``lost_read="empty"``), and so does every read of that stream
after; a stream whose device is gone can still be closed. What the user says is heard only
while the device is plugged in. Between utterances the device waits instead of producing
silence, as ``QueuedAudio`` does, so that the recogniser sees the same samples in every run.

Install it with ``monkeypatch.setitem(sys.modules, "sounddevice", FakePortAudio())``.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable
from typing import Literal

from vgpn_bt.speech.audio import DEFAULT_CHUNK_SAMPLES, SAMPLE_BYTES, SAMPLE_RATE


class PortAudioError(Exception):
    """sounddevice.PortAudioError."""


class FakePortAudio:
    """The ``sounddevice`` functions MicrophoneSource uses, over one fake microphone.

    Args:
        lost_read: what a read of a stream whose device went away does: raise, or give no
            samples.
    """

    PortAudioError = PortAudioError
    DEVICE = {"name": "Fake USB Microphone: Audio (hw:1,0)", "index": 0, "hostapi": 0,
              "max_input_channels": 1, "max_output_channels": 0,
              "default_samplerate": float(SAMPLE_RATE)}

    def __init__(self, *, lost_read: Literal["raise", "empty"] = "raise") -> None:
        self.lost_read = lost_read
        self.plugged = True
        self.opened = 0  # streams opened so far
        self._changed = threading.Condition()
        self._audio = bytearray()
        self._unplugs = 0

    # ---- the test's hands ----

    def say(self, chunks: Iterable[bytes]) -> None:
        """The user speaks (heard only while the device is plugged in), padded with silence to
        whole reads."""
        audio = b"".join(chunks)
        block = DEFAULT_CHUNK_SAMPLES * SAMPLE_BYTES
        audio += bytes(-len(audio) % block)
        with self._changed:
            if self.plugged:
                self._audio += audio
                self._changed.notify_all()

    def unplug(self) -> None:
        with self._changed:
            self.plugged = False
            self._unplugs += 1  # the streams opened before are dead
            self._audio.clear()
            self._changed.notify_all()

    def plug(self) -> None:
        with self._changed:
            self.plugged = True
            self._changed.notify_all()

    # ---- the sounddevice API ----

    def query_devices(self) -> list[dict]:
        return [dict(self.DEVICE)]

    def RawInputStream(self, *, samplerate: int, channels: int, dtype: str,  # noqa: N802
                       blocksize: int, device: int | str | None) -> _InputStream:
        assert (samplerate, channels, dtype) == (SAMPLE_RATE, 1, "int16")
        assert device in (None, 0, self.DEVICE["name"]), device
        with self._changed:
            if not self.plugged:
                raise PortAudioError("Error opening RawInputStream: Device unavailable "
                                     "[PaErrorCode -9985]")
            self.opened += 1
            return _InputStream(self, self._unplugs)


class _InputStream:
    """One RawInputStream on the fake device, opened after ``unplugs`` unplugs."""

    def __init__(self, portaudio: FakePortAudio, unplugs: int) -> None:
        self._portaudio = portaudio
        self._unplugs = unplugs
        self._closed = False

    def _device_gone(self) -> bool:
        return self._unplugs != self._portaudio._unplugs

    def start(self) -> None:
        if self._device_gone():
            raise PortAudioError("Error starting stream: Unanticipated host error")

    def read(self, frames: int) -> tuple[bytes, bool]:
        wanted = frames * SAMPLE_BYTES
        portaudio = self._portaudio
        with portaudio._changed:
            while True:
                if self._closed:
                    raise PortAudioError("Error reading stream: Invalid stream pointer")
                if self._device_gone():
                    if portaudio.lost_read == "empty":
                        return b"", False
                    raise PortAudioError("Error reading stream: Unanticipated host error "
                                         "[PaErrorCode -9999]: 'No such device' [ALSA error -19]")
                if len(portaudio._audio) >= wanted:
                    data = bytes(portaudio._audio[:wanted])
                    del portaudio._audio[:wanted]
                    return data, False
                portaudio._changed.wait()

    def stop(self) -> None:
        if self._device_gone():
            raise PortAudioError("Error stopping stream: Unanticipated host error")

    def close(self) -> None:
        with self._portaudio._changed:
            self._closed = True
            self._portaudio._changed.notify_all()
