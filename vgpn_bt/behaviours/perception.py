"""Perception leaves: capture an RGB-D frame, estimate where the person points."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import numpy as np
import py_trees

from vgpn_bt.behaviours.interaction import failure_ports, write_error, write_failure
from vgpn_bt.behaviours.ports import InputPort, OutputPort, Param
from vgpn_bt.behaviours.workers import WorkerLeaf

Status = py_trees.common.Status


class CaptureFrame(WorkerLeaf):
    """Grabs one fresh RGB-D frame and the camera pose in the map at that moment."""

    SERVICES = ("executor", "camera", "localization", "T_base_camera")
    PORTS = (
        OutputPort("frame", "/perception/frame", "the RgbdFrame"),
        OutputPort("T_map_camera", "/perception/T_map_camera", "camera pose in the map (4x4)"),
        OutputPort("capture_ms", "/perception/capture_ms", "capture time (ms)"),
        *failure_ports(),
    )
    PARAMS = (Param("timeout", float, "seconds to wait for a frame", 1.0, minimum=0.0),)

    def __init__(self, name: str, *, executor: Any, camera: Any, localization: Any,
                 T_base_camera: np.ndarray | None, timeout: float = 1.0,
                 remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, executor=executor, remap=remap)
        self.camera = camera
        self.localization = localization
        self.T_base_camera = T_base_camera
        self.timeout = timeout

    def start(self) -> Callable[[threading.Event], Any]:
        def capture(cancel: threading.Event) -> tuple[Any, np.ndarray]:
            frame = self.camera.grab(timeout_s=self.timeout)
            T_map_camera = self.localization.T_map_base() @ np.asarray(self.T_base_camera, float)
            return frame, T_map_camera

        return capture

    def finish(self, result: Any) -> py_trees.common.Status:
        frame, T_map_camera = result
        self.write("frame", frame)
        self.write("T_map_camera", T_map_camera)
        self.write("capture_ms", self.elapsed_s * 1000.0)
        self.feedback_message = "frame captured"
        return Status.SUCCESS

    def failed(self, error: BaseException) -> py_trees.common.Status:
        # No frame (unplugged, timed out) is the camera not working: "Sorry, my camera is not
        # working." rather than the catalogue's fallback "Sorry, something went wrong."
        write_failure(self, "device_fault", {"device": "camera"})
        return super().failed(error)


class EstimatePointing(WorkerLeaf):
    """Keypoints -> eye-wrist ray -> floor point P; FAILURE with the pointing failure's prompt."""

    SERVICES = ("executor", "estimator", "pointing")
    PORTS = (
        InputPort("frame", "/perception/frame", "the RgbdFrame"),
        InputPort("T_map_camera", "/perception/T_map_camera", "camera pose in the map (4x4)"),
        OutputPort("people", "/perception/people", "detected people (list of Person)"),
        OutputPort("result", "/pointing/result", "the PointingResult"),
        OutputPort("floor_point", "/pointing/floor_point", "P, the ray's floor hit (x, y) m"),
        OutputPort("used", "/pointing/used", "pointing was estimated this interaction (bool)"),
        OutputPort("pointing_ms", "/pointing/ms", "pose + geometry time (ms)"),
        *failure_ports(),
    )

    def __init__(self, name: str, *, executor: Any, estimator: Any,
                 pointing: Callable[..., Any], remap: dict[str, str] | None = None) -> None:
        super().__init__(name=name, executor=executor, remap=remap)
        self.estimator = estimator
        self.pointing = pointing

    def start(self) -> Callable[[threading.Event], Any]:
        frame = self.read("frame")
        T_map_camera = self.read("T_map_camera")
        self.write("used", True)
        self.write("result", None)
        self.write("floor_point", None)

        def estimate(cancel: threading.Event) -> tuple[list, Any]:
            if frame is None or T_map_camera is None:
                raise LookupError("no frame captured")
            people = self.estimator.estimate(frame.rgb)
            try:
                return people, self.pointing(people, frame, T_map_camera)
            except Exception as error:
                error.people = people  # type: ignore[attr-defined]
                raise

        return estimate

    def finish(self, result: Any) -> py_trees.common.Status:
        people, pointing = result
        self.write("people", list(people))
        self.write("result", pointing)
        self.write("floor_point", tuple(float(v) for v in pointing.floor_point))
        self.write("pointing_ms", self.elapsed_s * 1000.0)
        self.feedback_message = f"{pointing.arm} arm -> {self.read_point(pointing)}"
        return Status.SUCCESS

    @staticmethod
    def read_point(pointing: Any) -> str:
        x, y = pointing.floor_point
        return f"({x:.2f}, {y:.2f})"

    def failed(self, error: BaseException) -> py_trees.common.Status:
        self.write("people", list(getattr(error, "people", [])))
        self.write("pointing_ms", self.elapsed_s * 1000.0)
        write_error(self, error, "where_pointing")
        return super().failed(error)
