"""Safety and device-health leaves.

``RobotStateToBlackboard`` sits first under the root and runs every tick: it turns the base's
edge events (bumpers, cliffs, wheel drops) and the devices' health into blackboard keys and fires
the robot-mode machine's ``estop`` / ``fail`` / ``recover`` triggers. The guard conditions
(:class:`IsSafe`, :class:`DeviceHealthy`) read those keys, so a bump pre-empts whatever runs in
the same tick; :class:`SayHazard` says which hazard stopped the base and :class:`SayDeviceFault`
names the device that failed.
"""

from __future__ import annotations

import collections
import threading
from typing import Any

import py_trees

from vgpn_bt.behaviours.ports import InputPort, Leaf, OutputPort, Param
from vgpn_bt.behaviours.speech import Say, trigger_mode

Status = py_trees.common.Status

#: Edge event class name -> (hazard family, attribute naming the sensor, attribute "active").
_HAZARD_EVENTS = {
    "BumperEvent": ("bumper", "bumper", "pressed"),
    "CliffEvent": ("cliff", "sensor", "detected"),
    "WheelDropEvent": ("wheel_drop", "wheel", "dropped"),
}

#: Hazard family -> prompt key, worst first (a bump is the leaf's own ``prompt``).
HAZARD_PROMPTS = {"wheel_drop": "wheel_drop", "cliff": "cliff"}

UNSAFE_MODES = frozenset({"estop", "fault", "shutdown"})


def unusable_devices(health: dict[str, bool]) -> list[str]:
    """The devices the health table marks unusable, sorted."""
    return sorted(device for device, usable in health.items() if not usable)


def spoken_list(words: list[str]) -> str:
    """``camera``; ``camera and microphone``; ``base, camera and microphone``."""
    if len(words) <= 1:
        return "".join(words)
    return f"{', '.join(words[:-1])} and {words[-1]}"


class RobotStateToBlackboard(Leaf):
    """Publishes the base's hazards, pose, devices' health and the robot mode; always SUCCESS."""

    SERVICES = ("base", "localization", "mode", "health")
    PORTS = (
        OutputPort("hazards", "/base/hazards", "active hazards, e.g. ['bumper:left'] (list)"),
        OutputPort("tripped", "/base/tripped", "hazard edges since the last tick (list)"),
        OutputPort("connection", "/base/connection", "the driver's connection state (str)"),
        OutputPort("pose", "/robot/pose", "the robot in the map (Pose2D)"),
        OutputPort("health", "/robot/health", "device -> usable (dict of bool)"),
        OutputPort("mode", "/robot/mode", "the robot-mode machine state (str)"),
    )

    def __init__(self, name: str, *, base: Any, localization: Any, mode: Any,
                 health: dict | None = None, remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, remap=remap)
        self.base = base
        self.localization = localization
        self.mode = mode
        self.health = dict(health or {})
        self._lock = threading.Lock()
        self._events: collections.deque = collections.deque()
        self._active: set[str] = set()
        self._listening = False

    def setup(self, **kwargs: Any) -> None:
        if self.base is not None and not self._listening:
            self.base.add_listener(self.on_event)
            self._listening = True

    def on_event(self, event: Any) -> None:
        """The base's listener callback (driver thread): queue hazard edges for the next tick."""
        if type(event).__name__ in _HAZARD_EVENTS:
            with self._lock:
                self._events.append(event)

    def update(self) -> py_trees.common.Status:
        with self._lock:
            events = list(self._events)
            self._events.clear()
        tripped = []
        for event in events:
            family, sensor_field, active_field = _HAZARD_EVENTS[type(event).__name__]
            hazard = f"{family}:{getattr(event, sensor_field)}"
            if getattr(event, active_field):
                self._active.add(hazard)
                tripped.append(hazard)
            else:
                self._active.discard(hazard)
        self.write("hazards", sorted(self._active))
        self.write("tripped", tripped)
        health = {device: bool(check()) for device, check in self.health.items()}
        self.write("health", health)
        if not all(health.values()):
            trigger_mode(self.mode, "fail")
        elif self.mode is not None and self.mode.state == "fault":
            trigger_mode(self.mode, "recover")
        # After the health: a device that recovers while a hazard is still active leaves the
        # robot in estop, never "ready" for a tick (estop does not apply in fault: it waits).
        if tripped or self._active:
            trigger_mode(self.mode, "estop")
        connection = getattr(self.base, "connection", None)
        self.write("connection", str(getattr(connection, "state", "none")))
        if self.localization is not None:
            self.write("pose", self.localization.pose())
        self.write("mode", self.mode.state if self.mode is not None else "ready")
        self.feedback_message = f"mode {self.read_mode()} hazards {sorted(self._active)}"
        return Status.SUCCESS

    def read_mode(self) -> str:
        return self.mode.state if self.mode is not None else "ready"


class IsSafe(Leaf):
    """Condition: SUCCESS unless the robot mode is estop, fault or shutdown."""

    KIND = "Condition"
    PORTS = (InputPort("mode", "/robot/mode", "the robot-mode machine state (str)"),)

    def update(self) -> py_trees.common.Status:
        mode = self.read("mode", "ready")
        self.feedback_message = f"mode {mode}"
        return Status.FAILURE if mode in UNSAFE_MODES else Status.SUCCESS


class DeviceHealthy(Leaf):
    """Condition: SUCCESS when ``device`` (base, camera, microphone ...) reports usable."""

    KIND = "Condition"
    PORTS = (InputPort("health", "/robot/health", "device -> usable (dict of bool)"),)
    PARAMS = (Param("device", str, "the device name in the health table"),)

    def __init__(self, name: str, *, device: str, remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, remap=remap)
        self.device = device

    def update(self) -> py_trees.common.Status:
        health = self.read("health", {})
        usable = health.get(self.device, True)
        self.feedback_message = f"{self.device} {'ok' if usable else 'unhealthy'}"
        return Status.SUCCESS if usable else Status.FAILURE


class IsMode(Leaf):
    """Condition: SUCCESS when the robot mode is ``mode``."""

    KIND = "Condition"
    PORTS = (InputPort("current", "/robot/mode", "the robot-mode machine state (str)"),)
    PARAMS = (Param("mode", str, "the mode to match, e.g. estop"),)

    def __init__(self, name: str, *, mode: str, remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, remap=remap)
        self.mode = mode

    def update(self) -> py_trees.common.Status:
        current = self.read("current", "ready")
        self.feedback_message = f"mode {current}"
        return Status.SUCCESS if current == self.mode else Status.FAILURE


class WaitUntilClear(Leaf):
    """RUNNING while a hazard is active or a device is faulted; then leaves estop, SUCCESS."""

    SERVICES = ("mode",)
    PORTS = (
        InputPort("hazards", "/base/hazards", "active hazards (list)"),
        InputPort("health", "/robot/health", "device -> usable (dict of bool)"),
    )

    def __init__(self, name: str, *, mode: Any, remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, remap=remap)
        self.mode = mode

    def update(self) -> py_trees.common.Status:
        hazards = self.read("hazards", [])
        faulted = unusable_devices(self.read("health", {}))
        if hazards or faulted:
            self.feedback_message = f"waiting: {', '.join([*hazards, *faulted])}"
            return Status.RUNNING
        trigger_mode(self.mode, "clear")
        self.feedback_message = "clear"
        return Status.SUCCESS


class SayHazard(Say):
    """Speaks the prompt for the worst active hazard: a wheel drop, then a cliff, then ``prompt``
    (a bump). The hazard may already be gone when it speaks (a bumper released by the back-off),
    so the hazards tripped in the same tick count too."""

    PORTS = (
        *Say.PORTS,
        InputPort("hazards", "/base/hazards", "active hazards, e.g. ['cliff:left'] (list)"),
        InputPort("tripped", "/base/tripped", "hazard edges since the last tick (list)"),
    )
    PARAMS = (Param("prompt", str, "prompt catalogue key for a bump", "bumped"),)

    def prompt_key(self) -> str:
        families = {h.split(":", 1)[0] for h in [*self.read("hazards", []),
                                                 *self.read("tripped", [])]}
        for family in HAZARD_PROMPTS:
            if family in families:
                return HAZARD_PROMPTS[family]
        return self.prompt


class SayDeviceFault(Say):
    """Speaks ``prompt`` with ``{device}`` naming the unusable devices ("camera",
    "camera and microphone") from the health table."""

    PORTS = (
        *Say.PORTS,
        InputPort("health", "/robot/health", "device -> usable (dict of bool)"),
    )
    PARAMS = (Param("prompt", str, "prompt catalogue key with a {device} placeholder",
                    "device_fault"),)

    def prompt_fields(self) -> dict[str, Any]:
        devices = unusable_devices(self.read("health", {})) or ["device"]
        return {**super().prompt_fields(), "device": spoken_list(devices)}
