"""The Asus Xtion (or any OpenNI2 device, or an .oni recording) as a source of RgbdFrames.

One class reads a live device and a recording alike, through the real libOpenNI2:

* ``OpenNI2Camera()`` opens the first device, ``OpenNI2Camera("Dummy")`` a device by URI,
  ``OpenNI2Camera("walk.oni")`` a recording (checked by :func:`inspect_oni` first: libOpenNI2
  silently drops every frame of some broken files and can hang on others).
* Modes: depth 640×480@30 DEPTH_1_MM and colour 640×480@30 RGB888 by default on a device; a
  recording plays in its recorded modes. A mode the device does not offer is refused with the
  list it does offer. Mirroring is switched off (the PS1080 mirrors by default), depth-to-colour
  registration and depth/colour frame sync are switched on when the device supports them (files
  and the Dummy device do not: recordings carry depth already registered).
* Every read waits through ``wait_for_any_stream`` with a timeout: a bare ``read_frame`` blocks
  for ever when no frame comes. Depth and colour are paired by device timestamp.
* Grab-on-demand (:meth:`grab`: one fresh pair when asked, what VGPN needs) and streaming
  (:meth:`start_streaming` + :meth:`latest`: continuous, what pointing-only needs).
* Recordings play at manual speed (−1.0: a frame per read) with repeat off by default, so a test
  sees every frame exactly once, in order. Seeking is never used (it hangs on Debian's build).
* The connection lifecycle is a :class:`CameraConnection` machine: an unplugged device goes to
  ``disconnected`` and streaming reconnects every ``reconnect_interval_s``.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from drivers.xtion.connection import CameraConnection
from drivers.xtion.frame import XTION_HFOV_RAD, XTION_VFOV_RAD, Intrinsics, RgbdFrame
from drivers.xtion.library import OpenNI2Unavailable, load_openni2
from drivers.xtion.modes import (
    PIXEL_FORMAT_NAMES,
    XTION_COLOR_MODE,
    XTION_DEPTH_MODE,
    UnsupportedMode,
    VideoMode,
    choose_mode,
)
from drivers.xtion.oni_reader import OniFileInfo, OniFormatError, inspect_oni
from drivers.xtion.pairing import FramePairer, StreamFrame

logger = logging.getLogger(__name__)

PLAYBACK_MANUAL = -1.0  # a frame per read
DEVICE_MODE = "device"  # as a mode: keep whatever mode the device is in
_POLL_S = 0.05  # the longest single wait, so close() and deadlines are honoured promptly
_MIRRORING_PROPERTY = 7  # ONI_STREAM_PROPERTY_MIRRORING


class CameraError(RuntimeError):
    """Base of the camera's errors."""


class CameraNotFound(CameraError):
    """No device answers the URI (or there is no device at all)."""


class CameraDisconnected(CameraError):
    """The device went away (unplugged, or an OpenNI2 error while reading)."""


class GrabTimeout(CameraError, TimeoutError):
    """No depth/colour pair arrived within the timeout."""


class EndOfRecording(CameraError):
    """A recording played to its end (repeat is off): there are no more frames."""


@dataclass(frozen=True)
class CameraInfo:
    """What the opened device is and how it was configured.

    Args:
        uri: the device URI (a file path for recordings).
        vendor, name: as the driver reports them.
        is_file: a recording.
        depth_mode, color_mode: the configured modes.
        supported_depth_modes, supported_color_modes: what the device offers.
        registration: depth-to-colour registration on (in hardware).
        sync: depth/colour frame sync on.
        fov_rad: (HFOV, VFOV) of the colour stream, or None when the device reports none.
        intrinsics: of the colour image.
        frames: (depth, colour) frame counts of a recording, else None.
    """

    uri: str
    vendor: str
    name: str
    is_file: bool
    depth_mode: VideoMode
    color_mode: VideoMode
    supported_depth_modes: tuple[VideoMode, ...]
    supported_color_modes: tuple[VideoMode, ...]
    registration: bool
    sync: bool
    fov_rad: tuple[float, float] | None
    intrinsics: Intrinsics
    frames: tuple[int, int] | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (modes as text, intrinsics as a dict)."""
        i = self.intrinsics
        return {
            "uri": self.uri,
            "vendor": self.vendor,
            "name": self.name,
            "is_file": self.is_file,
            "depth_mode": str(self.depth_mode),
            "color_mode": str(self.color_mode),
            "supported_depth_modes": [str(m) for m in self.supported_depth_modes],
            "supported_color_modes": [str(m) for m in self.supported_color_modes],
            "registration": self.registration,
            "sync": self.sync,
            "fov_rad": list(self.fov_rad) if self.fov_rad else None,
            "intrinsics": {
                "fx": i.fx,
                "fy": i.fy,
                "cx": i.cx,
                "cy": i.cy,
                "width": i.width,
                "height": i.height,
            },
            "frames": list(self.frames) if self.frames else None,
        }


@dataclass
class _Session:
    """The OpenNI2 objects of one open connection."""

    device: Any
    depth: Any
    color: Any
    depth_mode: VideoMode
    color_mode: VideoMode
    is_file: bool
    frame_counts: tuple[int, int] | None
    listener: Any = None
    started_at: float = field(default_factory=time.monotonic)
    last_index: dict[str, int] = field(default_factory=lambda: {"depth": 0, "color": 0})


class OpenNI2Camera:
    """An OpenNI2 RGB-D camera: a live device or an .oni recording.

    Args:
        uri: None for the first device, a device URI ("Dummy", "1d27/0601@1/5"), or the path of
            an .oni recording.
        depth_mode, color_mode: the modes to configure; None means 640×480@30 (DEPTH_1_MM, RGB888)
            on a device and the recorded modes on a recording; :data:`DEVICE_MODE` keeps the
            device's current mode.
        registration: switch depth-to-colour registration on when the device supports it.
        sync: switch depth/colour frame sync on when the device supports it (live devices only).
        pair_tolerance_s: largest depth/colour timestamp gap of a pair; default half a frame.
        playback_speed: for recordings: −1.0 manual (a frame per read), 0.0 as fast as possible,
            1.0 real time.
        repeat: for recordings: loop at the end (off: :class:`EndOfRecording` after the last).
        stale_after_s: streaming marks the connection ``stale`` after this long without a pair.
        reconnect_interval_s: streaming retries a lost device this often.
    """

    def __init__(
        self,
        uri: str | Path | None = None,
        *,
        depth_mode: VideoMode | str | None = None,
        color_mode: VideoMode | str | None = None,
        registration: bool = True,
        sync: bool = True,
        pair_tolerance_s: float | None = None,
        playback_speed: float = PLAYBACK_MANUAL,
        repeat: bool = False,
        stale_after_s: float = 1.0,
        reconnect_interval_s: float = 1.0,
    ) -> None:
        self.uri = None if uri is None else str(uri)
        self._requested_depth_mode = depth_mode
        self._requested_color_mode = color_mode
        self._registration_wanted = registration
        self._sync_wanted = sync
        self._pair_tolerance_s = pair_tolerance_s
        self._playback_speed = float(playback_speed)
        self._repeat = bool(repeat)
        self._stale_after_s = float(stale_after_s)
        self._reconnect_interval_s = float(reconnect_interval_s)
        self.connection = CameraConnection(on_change=self._log_change)
        self.recording: OniFileInfo | None = None
        self._info: CameraInfo | None = None
        self._session: _Session | None = None
        self._io_lock = threading.RLock()
        self._pairer: FramePairer | None = None
        self._latest: RgbdFrame | None = None
        self._latest_seq = 0
        self._latest_error: CameraError | None = None
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._closed = True

    # ----------------------------------------------------------------- properties

    @property
    def is_recording(self) -> bool:
        """The URI names a file (an .oni recording) rather than a device."""
        return self.uri is not None and (self.uri.endswith(".oni") or Path(self.uri).is_file())

    @property
    def info(self) -> CameraInfo:
        """What was opened and how it is configured. Raises CameraError before open()."""
        if self._info is None:
            raise CameraError("camera not opened")
        return self._info

    @property
    def intrinsics(self) -> Intrinsics:
        """Intrinsics of the colour image (depth is registered to it)."""
        return self.info.intrinsics

    @property
    def streaming(self) -> bool:
        """True while the streaming thread runs."""
        return self._thread is not None and self._thread.is_alive()

    # ----------------------------------------------------------------- lifecycle

    def open(self) -> OpenNI2Camera:
        """Open and configure the device (or recording) and start both streams.

        Returns:
            self, for chaining.

        Raises:
            OpenNI2Unavailable: libOpenNI2 cannot be loaded (names the Debian package).
            OniFormatError: the recording is missing or broken (names file, offset, problem).
            CameraNotFound: no device answers the URI.
            UnsupportedMode: a requested mode is not offered (lists those that are).
            CameraError: the device lacks a depth or colour stream, or their sizes differ.
        """
        if self._session is not None:
            return self
        self._closed = False
        self._stop.clear()
        try:
            self._connect()
        except (OniFormatError, UnsupportedMode, OpenNI2Unavailable) as error:
            self.connection.fire("fail", reason=str(error))
            self._closed = True
            raise
        except CameraError as error:
            self.connection.fire("lost", reason=str(error))
            self._closed = True
            raise
        return self

    def close(self) -> None:
        """Stop streaming, stop and destroy the streams, close the device. Idempotent."""
        self._closed = True
        self.stop_streaming()
        with self._io_lock:
            self._release()
        self.connection.fire("shutdown", reason="closed")

    def __enter__(self) -> OpenNI2Camera:
        return self.open()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    # ----------------------------------------------------------------- frames

    def grab(self, timeout_s: float = 1.0) -> RgbdFrame:
        """One fresh depth/colour pair, captured after this call began.

        On a live device, frames that were waiting before the call are discarded first; on a
        recording, the next pair of the file is returned. While streaming, the next pair the
        streaming thread assembles is returned.

        Args:
            timeout_s: the longest wait.

        Returns:
            The pair as an RgbdFrame (depth in mm, registered to the colour image).

        Raises:
            GrabTimeout: no pair within ``timeout_s``.
            EndOfRecording: the recording has no more frames.
            CameraDisconnected: the device went away and could not be reopened.
            CameraError: the camera is not open.
        """
        deadline = time.monotonic() + timeout_s
        if self.streaming:
            return self._next_streamed(deadline)
        with self._io_lock:
            if self._closed:
                raise CameraError("camera not opened")
            if self._session is None or self.connection.state == "disconnected":
                self._reconnect()
            return self._read_pair(deadline, fresh=True)

    def start_streaming(self) -> None:
        """Read continuously in a thread; :meth:`latest` returns the newest pair.

        Raises:
            CameraError: the camera is not open.
        """
        if self._closed:
            raise CameraError("camera not opened")
        if self.streaming:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._stream_loop, name="xtion-stream", daemon=True)
        self._thread.start()

    def stop_streaming(self) -> None:
        """Stop the streaming thread (the streams stay open for :meth:`grab`)."""
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join(timeout=5.0)
        with self._cond:
            self._cond.notify_all()

    def latest(self) -> RgbdFrame | None:
        """The newest pair the streaming thread assembled, or None before the first."""
        with self._cond:
            return self._latest

    # ----------------------------------------------------------------- opening

    def _connect(self) -> None:
        self.connection.fire("connect", reason=self.uri or "first device")
        openni2 = load_openni2()
        if self.is_recording:
            self.recording = inspect_oni(self.uri)
        device = self._open_device(openni2)
        self.connection.fire("opened", reason=self._decode(device.get_device_info().uri))
        created: list[Any] = []
        try:
            session = self._configure(openni2, device, created)
        except BaseException:
            for handle in [*created, device]:  # nothing was started yet: no driver thread races
                handle.close()
            raise
        self._session = session
        self._pairer = FramePairer(tolerance_us=self._tolerance_us(session.depth_mode))
        if not session.is_file:
            session.listener = self._make_listener(openni2)
        self.connection.fire("configured", reason=str(self._info.depth_mode if self._info else ""))

    def _open_device(self, openni2: Any) -> Any:
        try:
            if self.uri is None:
                return openni2.Device.open_any()
            return openni2.Device(self.uri.encode())
        except Exception as error:  # OpenNIError: no such device / cannot open
            where = self.uri or "any device"
            raise CameraNotFound(f"cannot open {where}: {error}") from error

    def _configure(self, openni2: Any, device: Any, created: list[Any]) -> _Session:
        is_file = bool(device.is_file())
        if is_file:
            device.playback.speed = self._playback_speed
            device.playback.repeat = self._repeat
        depth = device.create_depth_stream()
        color = device.create_color_stream()
        created += [stream for stream in (depth, color) if stream is not None]
        if depth is None or color is None:
            missing = "depth" if depth is None else "colour"
            raise CameraError(f"{self.uri or 'the device'} has no {missing} stream")
        supported_depth = self._supported_modes(device, openni2.SENSOR_DEPTH)
        supported_color = self._supported_modes(device, openni2.SENSOR_COLOR)
        depth_mode = self._set_mode(
            openni2, depth, self._requested_depth_mode, XTION_DEPTH_MODE, supported_depth, is_file
        )
        color_mode = self._set_mode(
            openni2, color, self._requested_color_mode, XTION_COLOR_MODE, supported_color, is_file
        )
        if (depth_mode.width, depth_mode.height) != (color_mode.width, color_mode.height):
            raise CameraError(
                f"depth {depth_mode} and colour {color_mode} differ in size; a registered "
                "RgbdFrame needs both the same"
            )
        for stream in (depth, color):
            if stream.is_property_supported(_MIRRORING_PROPERTY):
                try:
                    stream.set_mirroring_enabled(False)
                except Exception as error:  # a recording reports but refuses it
                    logger.debug("mirroring not switched off: %s", error)
        registration = False
        if self._registration_wanted and device.is_image_registration_mode_supported(
            openni2.IMAGE_REGISTRATION_DEPTH_TO_COLOR
        ):
            device.set_image_registration_mode(openni2.IMAGE_REGISTRATION_DEPTH_TO_COLOR)
            registration = True
        sync = False
        if self._sync_wanted and not is_file:
            try:
                device.set_depth_color_sync_enabled(True)
                sync = True
            except Exception as error:  # Dummy refuses with ONI_STATUS_ERROR
                logger.debug("depth/colour sync unsupported: %s", error)
        fov = self._field_of_view(color)
        vfov = fov[1] if fov else XTION_VFOV_RAD
        intrinsics = Intrinsics.from_fov(
            width=color_mode.width, height=color_mode.height, vfov_rad=vfov
        )
        frame_counts = None
        if is_file:
            frame_counts = (depth.get_number_of_frames(), color.get_number_of_frames())
        depth.start()
        color.start()
        info = device.get_device_info()
        self._info = CameraInfo(
            uri=self._decode(info.uri),
            vendor=self._decode(info.vendor),
            name=self._decode(info.name),
            is_file=is_file,
            depth_mode=depth_mode,
            color_mode=color_mode,
            supported_depth_modes=tuple(supported_depth),
            supported_color_modes=tuple(supported_color),
            registration=registration,
            sync=sync,
            fov_rad=fov,
            intrinsics=intrinsics,
            frames=frame_counts,
        )
        if fov is None:
            logger.warning(
                "%s reports no field of view; using the Xtion's (%.4f, %.4f rad)",
                self._info.uri,
                XTION_HFOV_RAD,
                XTION_VFOV_RAD,
            )
        return _Session(device, depth, color, depth_mode, color_mode, is_file, frame_counts)

    @staticmethod
    def _supported_modes(device: Any, sensor: Any) -> list[VideoMode]:
        info = device.get_sensor_info(sensor)
        modes = []
        for mode in info.videoModes if info else []:
            name = PIXEL_FORMAT_NAMES.get(int(mode.pixelFormat))
            if name is not None:
                modes.append(VideoMode(mode.resolutionX, mode.resolutionY, mode.fps, name))
        return modes

    @staticmethod
    def _current_mode(stream: Any) -> VideoMode:
        mode = stream.get_video_mode()
        return VideoMode(
            mode.resolutionX, mode.resolutionY, mode.fps, PIXEL_FORMAT_NAMES[int(mode.pixelFormat)]
        )

    def _set_mode(
        self,
        openni2: Any,
        stream: Any,
        requested: VideoMode | str | None,
        default: VideoMode,
        supported: list[VideoMode],
        is_file: bool,
    ) -> VideoMode:
        name = "depth" if default is XTION_DEPTH_MODE else "colour"
        current = self._current_mode(stream)
        if requested == DEVICE_MODE:
            return current
        if not isinstance(requested, VideoMode | None):
            raise ValueError(f"{name} mode must be a VideoMode, None or {DEVICE_MODE!r}")
        if requested is None:
            if is_file:
                return current
            requested = default
        offered = supported if not is_file else [current]
        choose_mode(requested, offered, stream=name)
        if requested != current:
            try:
                stream.set_video_mode(
                    openni2.VideoMode(
                        pixelFormat=requested.pixel_format_id,
                        resolutionX=requested.width,
                        resolutionY=requested.height,
                        fps=requested.fps,
                    )
                )
            except Exception as error:
                raise UnsupportedMode(
                    f"{name} mode {requested} refused by the device: {error}"
                ) from error
        return requested

    @staticmethod
    def _field_of_view(stream: Any) -> tuple[float, float] | None:
        try:
            return float(stream.get_horizontal_fov()), float(stream.get_vertical_fov())
        except Exception:  # Dummy: ONI_STATUS_NOT_IMPLEMENTED
            return None

    def _make_listener(self, openni2: Any) -> Any:
        camera = self

        class _Listener(openni2.DeviceListener):
            def on_disconnected(self, devinfo: Any) -> None:
                if camera._info is not None and camera._decode(devinfo.uri) == camera._info.uri:
                    camera.connection.fire("lost", reason="device unplugged")

        try:
            return _Listener()
        except Exception as error:  # listener registration is a convenience, not a must
            logger.debug("no device listener: %s", error)
            return None

    # ----------------------------------------------------------------- reading

    def _read_pair(self, deadline: float, *, fresh: bool) -> RgbdFrame:
        session = self._session
        if session is None:
            raise CameraDisconnected(f"{self.uri or 'camera'} is disconnected")
        openni2 = load_openni2()

        streams = [session.depth, session.color]
        assert self._pairer is not None
        if fresh and not session.is_file:
            self._pairer.clear()
            self._drain(openni2, streams)
        while True:
            if self.connection.state == "disconnected":
                self._release()
                raise CameraDisconnected(f"{self.uri or 'camera'}: {self.connection.reason}")
            remaining = deadline - time.monotonic()
            if self._exhausted(session):
                self.connection.fire("ended", reason="recording played to its end")
                raise EndOfRecording(f"{self.uri}: recording played to its end")
            if remaining <= 0:
                raise GrabTimeout(f"no depth/colour pair from {self.uri or 'the camera'} in time")
            try:
                ready = openni2.wait_for_any_stream(streams, timeout=min(remaining, _POLL_S))
                if ready is None:
                    continue
                pair = self._take(ready, session)
            except Exception as error:  # OpenNIError while waiting/reading: the device is gone
                self.connection.fire("lost", reason=f"read failed: {error}")
                self._release()
                raise CameraDisconnected(f"{self.uri or 'camera'}: read failed: {error}") from error
            if pair is not None:
                return pair

    def _drain(self, openni2: Any, streams: list[Any]) -> None:
        while True:
            ready = openni2.wait_for_any_stream(streams, timeout=0)
            if ready is None:
                return
            ready.read_frame().close()

    def _take(self, stream: Any, session: _Session) -> RgbdFrame | None:
        frame = stream.read_frame()
        try:
            if stream is session.depth:
                image = self._depth_image(frame, session.depth_mode)
                kind = "depth"
            else:
                image = self._color_image(frame)
                kind = "color"
            item = StreamFrame(
                image=image, timestamp_us=int(frame.timestamp), frame_index=int(frame.frameIndex)
            )
        finally:
            frame.close()
        session.last_index[kind] = item.frame_index
        assert self._pairer is not None
        pair = self._pairer.add_depth(item) if kind == "depth" else self._pairer.add_color(item)
        if pair is None:
            return None
        depth, color = pair
        return RgbdFrame(
            rgb=color.image,
            depth_mm=depth.image,
            intrinsics=self.info.intrinsics,
            timestamp_us=depth.timestamp_us,
            frame_index=depth.frame_index,
            color_timestamp_us=color.timestamp_us,
            color_frame_index=color.frame_index,
        )

    @staticmethod
    def _depth_image(frame: Any, mode: VideoMode) -> np.ndarray:
        height, width, stride = frame.height, frame.width, frame.stride
        raw = np.frombuffer(frame.get_buffer_as_uint8(), np.uint8, count=height * stride)
        depth = raw.view("<u2").reshape(height, stride // 2)[:, :width].astype(np.uint16)
        if mode.pixel_format == "DEPTH_100_UM":
            depth = ((depth.astype(np.uint32) + 5) // 10).astype(np.uint16)
        return depth

    @staticmethod
    def _color_image(frame: Any) -> np.ndarray:
        height, width, stride = frame.height, frame.width, frame.stride
        raw = np.frombuffer(frame.get_buffer_as_uint8(), np.uint8, count=height * stride)
        return raw.reshape(height, stride)[:, : width * 3].reshape(height, width, 3).copy()

    def _exhausted(self, session: _Session) -> bool:
        if session.frame_counts is None or self._repeat:
            return False
        depth_count, color_count = session.frame_counts
        return (
            session.last_index["depth"] >= depth_count
            and session.last_index["color"] >= color_count
        )

    def _tolerance_us(self, mode: VideoMode) -> int:
        if self._pair_tolerance_s is not None:
            return int(self._pair_tolerance_s * 1e6)
        return int(0.5e6 / mode.fps)

    # ----------------------------------------------------------------- streaming

    def _stream_loop(self) -> None:
        while not self._stop.is_set():
            try:
                with self._io_lock:
                    if self._session is None or self.connection.state == "disconnected":
                        self._reconnect()
                    frame = self._read_pair(time.monotonic() + self._stale_after_s, fresh=False)
            except GrabTimeout:
                self.connection.fire("stalled", reason=f"no pair for {self._stale_after_s} s")
                continue
            except EndOfRecording as error:
                self.connection.fire("ended", reason=str(error))
                self._publish(None, error)
                return
            except (CameraDisconnected, CameraNotFound) as error:
                self._publish(None, CameraDisconnected(str(error)))
                self._stop.wait(self._reconnect_interval_s)
                continue
            except CameraError as error:
                self.connection.fire("fail", reason=str(error))
                self._publish(None, error)
                return
            if self.connection.state == "stale":
                self.connection.fire("resumed", reason="frames again")
            self._publish(frame, None)

    def _publish(self, frame: RgbdFrame | None, error: CameraError | None) -> None:
        with self._cond:
            if frame is not None:
                self._latest = frame
                self._latest_seq += 1
            self._latest_error = error
            self._cond.notify_all()

    def _next_streamed(self, deadline: float) -> RgbdFrame:
        with self._cond:
            seen = self._latest_seq
            while self._latest_seq == seen:
                if isinstance(self._latest_error, EndOfRecording):
                    raise self._latest_error
                remaining = deadline - time.monotonic()
                if remaining <= 0 or not self.streaming:
                    raise GrabTimeout(
                        f"no depth/colour pair from {self.uri or 'the camera'} in time"
                    )
                self._cond.wait(min(remaining, _POLL_S))
            assert self._latest is not None
            return self._latest

    def _reconnect(self) -> None:
        """Reopen a lost device (same URI, same modes)."""
        self.connection.fire("lost", reason="reconnecting")
        self._release()
        try:
            self._connect()
        except (OniFormatError, UnsupportedMode) as error:
            self.connection.fire("fail", reason=str(error))
            raise CameraError(str(error)) from error
        except CameraError as error:
            self.connection.fire("lost", reason=str(error))
            raise CameraDisconnected(str(error)) from error

    # ----------------------------------------------------------------- teardown

    def _release(self) -> None:
        session, self._session = self._session, None
        if session is None:
            return
        if session.listener is not None:
            session.listener.unregister()
        # Drivers deliver frames from their own threads and race stream teardown (segfaults
        # seen here): the DummyDevice's when streams stop within its first frame period, or are
        # destroyed right after stop(); the file player's when a stream is destroyed while it
        # delivers. So: let a just-started device settle, park the player (at manual speed it
        # waits for a read that never comes), stop, and give the threads a frame period.
        period = 1.0 / session.depth_mode.fps
        settle = session.started_at + max(3 * period, 0.15) - time.monotonic()
        if settle > 0 and not session.is_file:
            time.sleep(settle)
        if session.is_file:
            try:
                session.device.playback.speed = PLAYBACK_MANUAL
            except Exception as error:
                logger.debug("playback speed: %s", error)
        for stream in (session.depth, session.color):
            try:
                stream.stop()
            except Exception as error:  # a vanished device may refuse
                logger.debug("stream stop: %s", error)
        time.sleep(max(2 * period, 0.1))
        for handle in (session.depth, session.color, session.device):
            try:
                handle.close()
            except Exception as error:
                logger.debug("close: %s", error)

    @staticmethod
    def _decode(value: bytes | str) -> str:
        return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)

    def _log_change(self, previous: str, state: str, reason: str) -> None:
        logger.debug("camera %s: %s -> %s (%s)", self.uri or "any", previous, state, reason)
