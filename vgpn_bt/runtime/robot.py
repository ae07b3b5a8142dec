"""The real robot: a Kobuki on its serial port, an Xtion through OpenNI2, the microphone and
the loudspeaker, ticking the configured tree (``vgpn run CONFIG.yaml``).

Devices start in dependency order and stop in reverse; the base is stopped first on shutdown.
The runtime on them is assembled by :mod:`vgpn_bt.runtime.assembly`, as in the simulator.
"""

from __future__ import annotations

import contextlib
import logging

from vgpn_bt.config import RobotConfig
from vgpn_bt.runtime.assembly import DeviceStartError, RuntimeBuilder, load_world, start_base
from vgpn_bt.runtime.health import DebouncedHealth

logger = logging.getLogger(__name__)
logging.getLogger("transitions").setLevel(logging.WARNING)


def run_robot(config: RobotConfig, *, snapshot_path: str | None = None,
              max_duration_s: float | None = None) -> str:
    """Start the devices, tick the tree until SIGINT/SIGTERM, stop everything (base first).

    Args:
        config: the validated robot config.
        snapshot_path: record tick-by-tick snapshots there.
        max_duration_s: stop after this long (None: run until a signal).

    Returns:
        Why the loop stopped ("SIGINT", "SIGTERM", "timeout").

    Raises:
        DeviceStartError: a device did not start (nothing keeps running).
        TreeFileError: the configured tree file is bad.
        MissingPronunciation, GrammarError: a word of the world or the wake phrase that the
            recogniser cannot hear (before any device starts).
        UnsupportedMode, OniFormatError: the camera (or recording) ``camera.uri`` names cannot
            give the frames the robot needs (the base was started and stopped, never moved).
    """
    from drivers.xtion.camera import CameraError, OpenNI2Camera
    from vgpn_bt.perception.estimator import create_estimator
    from vgpn_bt.runtime.assembly import recognizer_options
    from vgpn_bt.runtime.speech_input import hearing_vocabulary
    from vgpn_bt.speech.audio import AudioError, MicrophoneSource
    from vgpn_bt.speech.recognizer import SpeechRecognizer

    builder = RuntimeBuilder(config)  # a bad tree file fails before any device starts
    semantic_map, occupancy = load_world(config)
    # So does a word the robot could not hear.
    recognizer = SpeechRecognizer(vocabulary=hearing_vocabulary(semantic_map.vocabulary()),
                                  **recognizer_options(config))
    with contextlib.ExitStack() as stack:
        base = start_base(config.port)
        stack.callback(base.stop)
        camera = OpenNI2Camera(config.camera_uri)
        try:
            camera.open()
            stack.callback(camera.close)
        except CameraError as error:
            raise DeviceStartError(f"Xtion {config.camera_uri or '(first device)'}: {error}") \
                from error
        microphone = MicrophoneSource(device=config.microphone)
        try:
            microphone.open()
            stack.callback(microphone.close)
        except AudioError as error:
            raise DeviceStartError(f"microphone: {error}") from error
        runtime = builder.build(
            base=base, camera=camera, audio=microphone, recognizer=recognizer,
            estimator=create_estimator(config.pose_model),
            semantic_map=semantic_map, occupancy=occupancy,
            device_health={
                "camera": DebouncedHealth(lambda: camera.connection.state != "faulted"),
            },
            snapshot_path=snapshot_path,
        )
        stack.callback(runtime.close)
        logger.info("running %s at %.0f Hz (Ctrl-C stops the base and exits)", config.tree,
                    config.tick_hz)
        return runtime.runner.run(max_duration_s=max_duration_s)
