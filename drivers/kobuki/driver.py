"""The Kobuki driver: pyserial, one reader thread, typed state, edge events, a velocity watchdog.

Behaviour (fact sheet §2.2, §5, §6, §8), with what differs from kobuki_core said plainly:

* the port is opened 115200 8N1 (a pyserial URL works too); buffered input is discarded;
* on every (re)connection it asks for hardware/firmware version and UDID after every frame until
  they arrive, and refuses firmware major != 1 (state ``faulted``, :class:`FirmwareIncompatible`);
* the velocity target is sent as (speed, radius) with kobuki_core's conversion right away and
  again after every feedback frame; only while ``streaming`` -- in every other state the driver
  sends zero, so the base never moves on a link it has not identified;
* the firmware keeps executing the last command it received, for ever: so a stop is a zero
  *written*, never a command left unsent. On going stale, on a fault, on the watchdog, on
  :meth:`KobukiDriver.stop` and on every :meth:`KobukiDriver.set_velocity` outside ``streaming``,
  zero is written at once, and while the port is open but not streaming the reader writes zero
  again every ``zero_resend_s`` (the receive line may be dead while the transmit line works);
* watchdog: a target older than ``watchdog_s`` (0.6 s, kobuki_ros' cmd_vel timeout) becomes zero,
  since the firmware has no watchdog of its own;
* no good frame for ``stale_after_s`` (0.1 s) -> ``stale``, but only once the port has been
  checked for bytes already waiting (a reader that was itself kept from running is not a dead
  link); the next good frame -> ``streaming``;
* the port going away -> ``disconnected``, reopened with exponential back-off (0.05 s ..
  0.25 s: an unplugged base keeps executing its last command, so every tenth of a second between
  the cable coming back and the first zero is up to 3 cm driven blind; a failed open is cheap);
* bytes but no valid frame for ``not_kobuki_after_s`` -> ``faulted`` (:class:`NotAKobuki`).

Safety: the driver stops the base by itself, so even a bare driver with nothing above it (no
navigation, no safety monitor) never keeps pushing into a hazard. The firmware does not.

* while any bumper or cliff bit is set in the latest frame, the forward part of the velocity is
  sent as zero: reversing and turning in place still go through (a back-off such as
  v = -0.1 m/s, w = +-0.4 rad/s works), forward motion resumes once every bit is clear;
* while any wheel-drop bit is set, zero is sent whatever the target;
* the decision is taken on (v, w) just before the (speed, radius) conversion and the write, under
  the driver's lock, for the resend after each frame and for :meth:`KobukiDriver.set_velocity`
  alike; the target itself is kept, so nothing needs re-commanding after a release;
* a frame's edge events (bumper, cliff, wheel drop...) reach the listeners before that frame's
  velocity is sent, so a listener that reacts (e.g. commands a back-off) is heard first.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import serial

from drivers.kobuki.battery import BatteryStatus, battery_status
from drivers.kobuki.commands import (
    REQUEST_IDENTITY,
    BaseControl,
    GetControllerGain,
    OutputRegister,
    RequestExtra,
    SetControllerGain,
    Sound,
    SoundSequence,
    command_frame,
)
from drivers.kobuki.connection import ConnectionLifecycle
from drivers.kobuki.errors import (
    CommandRefused,
    FirmwareIncompatible,
    KobukiError,
    KobukiTimeout,
    NotAKobuki,
)
from drivers.kobuki.events import ConnectionEvent, EdgeDetector, notify
from drivers.kobuki.feedback import (
    BasicSensorData,
    CliffADC,
    ControllerInfo,
    DockingIR,
    FirmwareVersion,
    GeneralPurposeInput,
    HardwareVersion,
    Inertia,
    MotorCurrent,
    ThreeAxisGyro,
    UniqueDeviceId,
)
from drivers.kobuki.kinematics import velocity_to_arc
from drivers.kobuki.odometry import DiffDriveOdometry, Odometry
from drivers.kobuki.packet_finder import FinderStats, Frame, PacketFinder
from drivers.kobuki.protocol import BAUDRATE
from drivers.kobuki.serial_link import SerialLink
from drivers.kobuki.timing import GapHistogram

log = logging.getLogger(__name__)

RECOMMENDED_FIRMWARE = ((1, 1, 4), (1, 2, 0))
_HAZARD_CLEAR = (0, 0, 0)  # (bumper, cliff, wheel_drop) bits of the latest BasicSensorData
_RECORD_SLOTS = {
    BasicSensorData: "basic_sensor", DockingIR: "docking_ir", Inertia: "inertia",
    CliffADC: "cliff_adc", MotorCurrent: "current", ThreeAxisGyro: "gyro",
    GeneralPurposeInput: "gp_input", HardwareVersion: "hardware_version",
    FirmwareVersion: "firmware_version", UniqueDeviceId: "udid", ControllerInfo: "controller_info",
}  # fmt: skip


@dataclass(frozen=True)
class KobukiState:
    """A consistent copy of everything the driver knows, taken under its lock.

    Record fields are the latest decoded sub-payloads (None until one arrived).
    """

    connection: str
    stamp: float  # host monotonic time of the latest good frame (0.0: none yet)
    odometry: Odometry
    battery: BatteryStatus | None
    commanded: tuple[int, int]  # (speed mm/s, radius mm) sent after each frame
    watchdog_tripped: bool
    basic_sensor: BasicSensorData | None = None
    docking_ir: DockingIR | None = None
    inertia: Inertia | None = None
    cliff_adc: CliffADC | None = None
    current: MotorCurrent | None = None
    gyro: ThreeAxisGyro | None = None
    gp_input: GeneralPurposeInput | None = None
    hardware_version: HardwareVersion | None = None
    firmware_version: FirmwareVersion | None = None
    udid: UniqueDeviceId | None = None
    controller_info: ControllerInfo | None = None
    stats: FinderStats | None = None


Listener = Callable[[object], None]


class KobukiDriver:
    """Direct serial driver for a Kobuki base (TurtleBot 2).

    Args:
        port: device path or pyserial URL (default ``/dev/kobuki``).
        baudrate: 115200 on every Kobuki.
        use_imu_heading: odometry heading from the gyro (default) or from the encoders.
        watchdog_s: a velocity older than this is replaced by zero.
        stale_after_s: no good frame for this long makes the link ``stale``.
        not_kobuki_after_s: bytes but no valid frame for this long after opening is a fault.
        reconnect_backoff_s: (first, longest) wait between attempts to reopen a lost port.
        read_timeout_s: the reader thread's poll period when the line is silent.
        zero_resend_s: how often zero is written again while the port is open but not streaming.
    """

    def __init__(
        self,
        port: str = "/dev/kobuki",
        *,
        baudrate: int = BAUDRATE,
        use_imu_heading: bool = True,
        watchdog_s: float = 0.6,
        stale_after_s: float = 0.1,
        not_kobuki_after_s: float = 2.0,
        reconnect_backoff_s: tuple[float, float] = (0.05, 0.25),
        read_timeout_s: float = 0.025,
        zero_resend_s: float = 0.05,
    ) -> None:
        self.port = port
        self.baudrate = baudrate
        self.watchdog_s = watchdog_s
        self.stale_after_s = stale_after_s
        self.not_kobuki_after_s = not_kobuki_after_s
        self.reconnect_backoff_s = reconnect_backoff_s
        self.read_timeout_s = read_timeout_s
        self.zero_resend_s = zero_resend_s
        self.outputs = OutputRegister()
        self._odometry = DiffDriveOdometry(use_imu_heading=use_imu_heading)
        self._lock = threading.RLock()
        self._write_lock = threading.Lock()
        self._changed = threading.Condition(self._lock)
        self._listeners: list[Listener] = []
        self._records: dict[str, object] = {}
        self._battery: BatteryStatus | None = None
        self._edges = EdgeDetector()
        self._link: SerialLink | None = None
        self._finder = PacketFinder()
        self._target = (0.0, 0.0)  # (v m/s, w rad/s) as asked; the hazard stop applies on sending
        self._target_time = 0.0
        self._hazard = _HAZARD_CLEAR
        self._watchdog_tripped = False
        self._sent = (0, 0)
        self._sent_at = 0.0  # host monotonic time of the latest velocity written
        self._last_frame = 0.0
        self._opened_at = 0.0
        self._bytes_since_open = 0
        self._frames_since_open = 0
        self._fault: KobukiError | None = None
        self._frame_gaps = GapHistogram()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.connection = ConnectionLifecycle(on_change=self._connection_changed)

    # ----------------------------------------------------------------- lifecycle

    def start(self) -> KobukiDriver:
        """Open the port and start the reader thread. Returns self.

        A no-op while running; after a fault it stops and begins again (re-identifying).

        Raises:
            PortNotFound, PortPermissionDenied, PortOpenFailed: when the first open fails (the
                message names the port and says what to do). Later losses are retried.
        """
        if self.connection.state == "faulted":  # start afresh after a fault
            self.stop()
        if self._thread is not None:
            return self
        self._stop.clear()
        self._fault = None
        self.connection.connect(reason=f"opening {self.port}")
        try:
            self._open()
        except KobukiError as error:
            self.connection.shutdown(reason=str(error))
            raise
        self._thread = threading.Thread(target=self._run, name="kobuki-reader", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Send zero velocity, stop the reader thread and close the port."""
        with self._lock:
            self._target = (0.0, 0.0)
        self._stop.set()
        if self._thread is not None:
            if self._thread is not threading.current_thread():  # stop() from a listener
                self._thread.join(timeout=2.0)
            self._thread = None
        # A tty's close lets written bytes drain (the driver's closing_wait), so this zero leaves.
        self._send_velocity((0.0, 0.0))
        self._close()
        self.connection.shutdown(reason="stopped")

    def __enter__(self) -> KobukiDriver:
        return self.start()

    def __exit__(self, *exc_info) -> None:
        self.stop()

    def wait_until_streaming(self, timeout: float = 5.0) -> None:
        """Block until the connection is ``streaming``.

        Raises:
            FirmwareIncompatible, NotAKobuki: the connection faulted.
            KobukiTimeout: not streaming within ``timeout`` (the message says what was seen).
        """
        deadline = time.monotonic() + timeout
        with self._changed:
            while True:
                state = self.connection.state
                if state == "streaming":
                    return
                if state == "faulted" and self._fault is not None:
                    raise self._fault
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise KobukiTimeout(self._diagnose(timeout))
                self._changed.wait(remaining)

    # ----------------------------------------------------------------- commands

    def set_velocity(self, linear: float, angular: float) -> None:
        """Drive at ``linear`` m/s and ``angular`` rad/s until the next call or the watchdog.

        Sent at once while streaming, and again after every feedback frame; in any other state
        zero is written instead. While a bumper or cliff is active the forward part is sent as
        zero, while a wheel is dropped nothing moves (see the module's safety notes); the target
        is kept and applies again after the release.

        Raises:
            ValueError: for a non-finite value (nothing is sent).
        """
        velocity_to_arc(linear, angular)  # refuses non-finite values before anything changes
        with self._lock:
            self._target = (float(linear), float(angular))
            self._target_time = time.monotonic()
            self._watchdog_tripped = False
            self._send_velocity(self._velocity_to_send())

    def odometry(self) -> Odometry:
        """The latest odometry (pose in the odometry frame and velocities)."""
        return self._odometry.pose

    def reset_odometry(self) -> None:
        """Pose back to (0, 0, 0); the gyro heading offset is re-captured."""
        self._odometry.reset()

    def play_sound(self, name: str) -> None:
        """One of the firmware's sound sequences (``on``, ``off``, ``button``, ``error``...)."""
        self._send(SoundSequence.named(name))

    def play_tone(self, *, frequency_hz: float, duration_s: float) -> None:
        self._send(Sound.tone(frequency_hz=frequency_hz, duration_s=duration_s))

    def set_led(self, index: int, colour: str) -> None:
        """LED 1 or 2 to off/red/green/orange; the power rails keep their state."""
        self._send(self.outputs.led(index, colour))

    def set_digital_outputs(self, values: tuple[bool, bool, bool, bool]) -> None:
        self._send(self.outputs.digital_outputs(values))

    def set_power_rail(self, rail: int, on: bool) -> None:
        """One external power rail (``drivers.kobuki.commands.POWER_*``) on or off."""
        self._send(self.outputs.power(rail=rail, on=on))

    def set_controller_gain(self, *, kp: float, ki: float, kd: float) -> None:
        """User PID gains for the wheels.

        Raises:
            CommandRefused: before the firmware is known, or for firmware older than 1.2.0.
        """
        self._require_gains()
        self._send(SetControllerGain.from_gains(kp=kp, ki=ki, kd=kd))

    def request_controller_gain(self) -> None:
        """Ask for the gains; they appear as ``snapshot().controller_info``.

        Raises:
            CommandRefused: before the firmware is known, or for firmware older than 1.2.0.
        """
        self._require_gains()
        self._send(GetControllerGain())

    # ----------------------------------------------------------------- state

    def snapshot(self) -> KobukiState:
        """Everything the driver knows, consistently."""
        with self._lock:
            return KobukiState(
                connection=self.connection.state,
                stamp=self._last_frame,
                odometry=self._odometry.pose,
                battery=self._battery,
                commanded=self._sent,
                watchdog_tripped=self._watchdog_tripped,
                stats=FinderStats(**self._finder.stats.to_json()),
                **self._records,
            )

    def frame_timing(self) -> dict:
        """Gaps between the frames the reader handled since start (``timing.GapHistogram``)."""
        return self._frame_gaps.to_json()

    def add_listener(self, callback: Listener) -> None:
        """``callback(event)`` for every edge event and connection change (reader thread)."""
        with self._lock:
            self._listeners.append(callback)

    def remove_listener(self, callback: Listener) -> None:
        with self._lock:
            self._listeners.remove(callback)

    # ----------------------------------------------------------------- port

    def _open(self) -> None:
        link = SerialLink.open(self.port, baudrate=self.baudrate,
                               read_timeout_s=self.read_timeout_s)
        with self._lock:
            self._link = link
            self._finder = PacketFinder()
            # Identify again: the base behind the port may have been re-flashed or swapped.
            for slot in ("hardware_version", "firmware_version", "udid", "controller_info"):
                self._records.pop(slot, None)
            self._opened_at = time.monotonic()
            self._bytes_since_open = 0
            self._frames_since_open = 0
        self._frame_gaps.restart()
        self.connection.opened(reason=f"{self.port} open")

    def _close(self) -> None:
        with self._lock:
            link, self._link = self._link, None
        if link is not None:
            try:
                link.close()
            except (serial.SerialException, OSError):
                log.debug("closing %s failed", self.port, exc_info=True)

    def _send(self, command) -> bool:
        """Write one command frame; False if the port is closed or the write failed."""
        frame = command_frame(command)
        with self._write_lock:
            link = self._link
            if link is None:
                return False
            try:
                link.write(frame)
            except (serial.SerialException, OSError) as error:
                log.warning("writing to %s failed: %s", self.port, error)
                return False
        return True

    def _send_velocity(self, velocity: tuple[float, float]) -> None:
        """Send (v, w) with the hazard stop applied, as (speed, radius).

        The hazard bits are read and the command written under the lock, so no command decided
        before a hazard frame was handled can be written after it.
        """
        with self._lock:
            arc = velocity_to_arc(*self._hazard_limited(velocity))
            if self._send(BaseControl(*arc)):
                self._sent = arc
                self._sent_at = time.monotonic()

    def _velocity_to_send(self) -> tuple[float, float]:
        """The target while streaming, zero in every other state (call under the lock)."""
        return self._target if self.connection.state == "streaming" else (0.0, 0.0)

    def _hazard_limited(self, velocity: tuple[float, float]) -> tuple[float, float]:
        linear, angular = velocity
        bumper, cliff, wheel_drop = self._hazard
        if wheel_drop:
            return 0.0, 0.0
        if bumper or cliff:
            return min(linear, 0.0), angular
        return linear, angular

    # ----------------------------------------------------------------- reader thread

    def _run(self) -> None:
        try:
            self._read_until_stopped()
        except Exception as error:  # the thread that stops the base must not die silently
            log.exception("the reader of %s failed", self.port)
            self._fail(KobukiError(f"the driver of {self.port} failed: {error!r}"))
            self._close()

    def _read_until_stopped(self) -> None:
        backoff = self.reconnect_backoff_s[0]
        while not self._stop.is_set():
            link = self._link
            if link is None:
                if self._stop.wait(backoff):
                    break
                try:
                    self.connection.connect(reason=f"reopening {self.port}")
                    self._open()
                    backoff = self.reconnect_backoff_s[0]
                except KobukiError as error:
                    log.debug("reconnect: %s", error)
                    self.connection.port_lost(reason=str(error))
                    backoff = min(2.0 * backoff, self.reconnect_backoff_s[1])
                continue
            try:
                data = link.read_chunk(self.read_timeout_s)
            except (serial.SerialException, OSError, TypeError, AttributeError) as error:
                self._port_lost(f"{self.port} went away: {error}")
                backoff = self.reconnect_backoff_s[0]
                continue
            now = time.monotonic()
            if data:
                self._bytes_since_open += len(data)
                for frame in self._finder.feed(data):
                    self._handle_frame(frame, now)
            self._check_timers(now)
            self._resend_zero_while_not_streaming()
            if self.connection.state == "faulted":
                self._send_velocity((0.0, 0.0))
                self._close()
                break

    def _port_lost(self, reason: str) -> None:
        log.warning("%s", reason)
        self._close()
        with self._lock:
            self._target = (0.0, 0.0)
        self.connection.port_lost(reason=reason)

    def _handle_frame(self, frame: Frame, now: float) -> None:
        events: list = []
        self._frame_gaps.mark(time.monotonic())
        with self._lock:
            self._last_frame = now
            self._frames_since_open += 1
            for record in frame.records:
                slot = _RECORD_SLOTS.get(type(record))
                if slot is not None:
                    self._records[slot] = record
            basic = frame.get(BasicSensorData)
            if basic is not None:
                inertia = frame.get(Inertia)
                self._odometry.update(
                    timestamp_ms=basic.timestamp_ms,
                    left_encoder=basic.left_encoder,
                    right_encoder=basic.right_encoder,
                    stamp=now,
                    gyro_angle=inertia.angle_rad if inertia is not None else None,
                    gyro_rate=inertia.angle_rate_rad_s if inertia is not None else None,
                )
                self._battery = battery_status(voltage=basic.battery_v, charger=basic.charger)
                self._hazard = (basic.bumper, basic.cliff, basic.wheel_drop)
                events = self._edges.feed(
                    basic, battery=self._battery, cliff_adc=frame.get(CliffADC), stamp=now
                )
            state = self.connection.state
        if state == "identifying":
            self._identify()
        elif state == "stale":
            self.connection.recovered(reason="frames again")
        self._check_watchdog(now)
        for event in events:  # before this frame's velocity: listeners hear of a bump first
            self._emit(event)
        with self._lock:
            self._send_velocity(self._velocity_to_send())
        if self.connection.state == "identifying":
            self._send(RequestExtra(REQUEST_IDENTITY))

    def _identify(self) -> None:
        with self._lock:
            firmware = self._records.get("firmware_version")
            ready = firmware is not None and "udid" in self._records
        if firmware is None:
            return
        if firmware.major != 1:
            self._fail(FirmwareIncompatible(self.port, str(firmware)))
            return
        if not ready:
            return
        if firmware.version not in RECOMMENDED_FIRMWARE:
            log.warning(
                "firmware %s on %s does not match a recommended version (1.1.4, 1.2.0)",
                firmware, self.port,
            )  # fmt: skip
        hardware = self._records.get("hardware_version")
        self.connection.identified(
            reason=f"hardware {hardware}, firmware {firmware}, udid {self._records['udid']}"
        )

    def _check_timers(self, now: float) -> None:
        state = self.connection.state
        silent = now - self._last_frame
        if (
            state == "streaming"
            and silent > self.stale_after_s
            # Bytes waiting may be frames a starved reader has not read yet; but bytes that
            # never make a frame (noise) must not put the verdict off for ever.
            and (silent > 2.0 * self.stale_after_s or not self._port_has_bytes())
        ):
            with self._lock:
                self._target = (0.0, 0.0)
                self._send_velocity((0.0, 0.0))  # written before anyone hears of the loss
            self.connection.lost(
                reason=f"no good frame from {self.port} for {self.stale_after_s:.2f} s"
            )
            # A set_velocity() between the zero and the change saw "streaming": zero again.
            with self._lock:
                self._target = (0.0, 0.0)
                self._send_velocity((0.0, 0.0))
        elif (
            state == "identifying"
            and self._frames_since_open == 0
            and self._bytes_since_open > 0
            and now - self._opened_at > self.not_kobuki_after_s
        ):
            stats = self._finder.stats
            self._fail(
                NotAKobuki(
                    self.port,
                    seconds=now - self._opened_at,
                    bytes_seen=self._bytes_since_open,
                    checksum_errors=stats.checksum_errors,
                )
            )
        self._check_watchdog(now)

    def _port_has_bytes(self) -> bool:
        link = self._link
        return link is not None and link.bytes_waiting()

    def _resend_zero_while_not_streaming(self) -> None:
        """Outside ``streaming`` no frame is trusted to prompt a send: write zero on a timer."""
        with self._lock:
            if self.connection.state == "streaming" or self._link is None:
                return
            if time.monotonic() - self._sent_at >= self.zero_resend_s:
                self._send_velocity((0.0, 0.0))

    def _check_watchdog(self, now: float) -> None:
        with self._lock:
            if self._target == (0.0, 0.0) or now - self._target_time <= self.watchdog_s:
                return
            self._target = (0.0, 0.0)
            self._watchdog_tripped = True
        log.warning("no velocity command for %.2f s: stopping the base", self.watchdog_s)
        self._send_velocity((0.0, 0.0))

    def _fail(self, error: KobukiError) -> None:
        log.error("%s", error)
        with self._lock:
            self._fault = error
            self._target = (0.0, 0.0)
        self._send_velocity((0.0, 0.0))
        self.connection.fail(reason=str(error))

    def _require_gains(self) -> None:
        with self._lock:
            firmware = self._records.get("firmware_version")
        if firmware is None or firmware.version < (1, 2, 0):
            raise CommandRefused(
                f"controller gains need firmware >= 1.2.0; {self.port} reports "
                f"{firmware if firmware is not None else 'no firmware version yet'}"
            )

    def _diagnose(self, timeout: float) -> str:
        state = self.connection.state
        if self._link is None:
            return f"{self.port} is not open (state {state}) after {timeout:.1f} s: " + (
                self.connection.reason or "is the Kobuki plugged in?"
            )
        if self._bytes_since_open == 0:
            return (
                f"no data from {self.port} in {timeout:.1f} s (state {state}): is the Kobuki "
                f"switched on? It streams by itself when powered"
            )
        if self._frames_since_open == 0:
            return f"bytes but no valid frame from {self.port} in {timeout:.1f} s (state {state})"
        return (
            f"{self.port} streams frames but did not answer the version/UDID request in "
            f"{timeout:.1f} s (state {state})"
        )

    # ----------------------------------------------------------------- events

    def _connection_changed(self, previous: str, state: str, reason: str) -> None:
        with self._changed:
            self._changed.notify_all()
        if previous != state:
            log.info("kobuki %s: %s -> %s (%s)", self.port, previous, state, reason)
            self._emit(ConnectionEvent(previous, state, reason, time.monotonic()))

    def _emit(self, event: object) -> None:
        with self._lock:
            listeners = list(self._listeners)
        notify(listeners, event)
