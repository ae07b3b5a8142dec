"""The real robot: a Kobuki on its serial port, an Xtion through OpenNI2, the microphone and
the loudspeaker, ticking the configured tree (``vgpn run CONFIG.yaml``).

Devices start in dependency order and stop in reverse; the base is stopped first on shutdown.
"""

from __future__ import annotations

import contextlib
import logging
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from vgpn_bt.behaviours.loader import load_tree
from vgpn_bt.behaviours.nodes import build_registry
from vgpn_bt.behaviours.services import Services
from vgpn_bt.config import RobotConfig
from vgpn_bt.runtime.health import DebouncedHealth, base_streaming, listener_alive
from vgpn_bt.runtime.limits import limited_controller, limited_motion
from vgpn_bt.runtime.localization import ServiceLocalization
from vgpn_bt.runtime.mode import RobotMode
from vgpn_bt.runtime.runner import TreeRunner, check_tree_file
from vgpn_bt.runtime.speech_input import ListenerSpeechInput, hearing_vocabulary
from vgpn_bt.world.frames import Pose2D

logger = logging.getLogger(__name__)
logging.getLogger("transitions").setLevel(logging.WARNING)


class DeviceStartError(RuntimeError):
    """A device could not be started; the message names it and says what was tried."""


def navigation_service(config: RobotConfig, base: Any, costmap: Any, *,
                       objects: tuple = ()) -> Any:
    """The navigation service (not started) at the config's initial pose and speed limits.

    Args:
        config: the robot config (``initial_pose``, ``max_linear``, ``max_angular``).
        base: the Kobuki driver.
        costmap: the static costmap.
        objects: semantic-map objects for the plots.
    """
    from vgpn_bt.navigation.service import NavigationService

    limits = {"max_linear": config.max_linear, "max_angular": config.max_angular}
    return NavigationService(base, costmap, initial_pose=Pose2D(*config.initial_pose),
                             controller=limited_controller(**limits),
                             motion=limited_motion(**limits), objects=objects)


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
    """
    from drivers.kobuki.driver import KobukiDriver
    from drivers.kobuki.errors import KobukiError
    from drivers.xtion.camera import CameraError, OpenNI2Camera
    from vgpn_bt import decision
    from vgpn_bt.language.parser import CommandParser
    from vgpn_bt.navigation.costmap import Costmap
    from vgpn_bt.perception.estimator import create_estimator
    from vgpn_bt.pointing import estimate_pointing
    from vgpn_bt.speech.audio import AudioError, MicrophoneSource
    from vgpn_bt.speech.listener import Listener
    from vgpn_bt.speech.prompts import PromptCatalogue
    from vgpn_bt.speech.recognizer import SpeechRecognizer
    from vgpn_bt.speech.tts import Speaker
    from vgpn_bt.world.occupancy import load_occupancy_map
    from vgpn_bt.world.semantic_map import load_semantic_map

    check_tree_file(config.tree)  # a bad tree file fails before any device starts
    semantic_map = load_semantic_map(config.semantic_map)
    occupancy = (load_occupancy_map(config.occupancy_map) if config.occupancy_map
                 else semantic_map.load_occupancy())
    vocabulary = semantic_map.vocabulary()
    with contextlib.ExitStack() as stack:
        base = KobukiDriver(config.port)
        try:
            base.start()
            stack.callback(base.stop)
            base.wait_until_streaming(timeout=5.0)
        except KobukiError as error:
            raise DeviceStartError(f"Kobuki on {config.port}: {error}") from error
        base.reset_odometry()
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
        costmap = Costmap.from_occupancy(occupancy)
        navigation = navigation_service(config, base, costmap,
                                        objects=semantic_map.objects).start()
        stack.callback(navigation.stop)
        recognizer_options: dict[str, Any] = {"vocabulary": hearing_vocabulary(vocabulary),
                                              "wake_phrase": config.wake_phrase}
        if config.wake_threshold is not None:
            recognizer_options["wake_threshold"] = config.wake_threshold
        parser = CommandParser(vocabulary=vocabulary)
        parser.parse("stop")  # load the language model before the first command
        listener = Listener(microphone, SpeechRecognizer(**recognizer_options))
        listener.start()
        stack.callback(listener.stop)
        executor = ThreadPoolExecutor(max_workers=4, thread_name_prefix="vgpn-worker")
        stack.callback(executor.shutdown, wait=False, cancel_futures=True)
        services = Services(
            executor=executor,
            speech=ListenerSpeechInput(listener),
            parser=parser,
            speaker=Speaker(voice=config.voice, listener=listener),
            prompts=PromptCatalogue.load(),
            camera=camera,
            estimator=create_estimator(config.pose_model),
            pointing=estimate_pointing,
            T_base_camera=config.T_base_camera,
            decision=decision,
            semantic_map=semantic_map,
            costmap=costmap,
            navigation=navigation,
            base=base,
            localization=ServiceLocalization(navigation.pose),
            mode=RobotMode(),
            health={
                "base": base_streaming(base),
                "camera": DebouncedHealth(lambda: camera.connection.state != "faulted"),
                "microphone": listener_alive(listener),
            },
        )
        loaded = load_tree(config.tree, build_registry(services))
        runner = TreeRunner(loaded, services=services, rate_hz=config.tick_hz,
                            snapshot_path=snapshot_path)
        runner.setup()
        logger.info("running %s at %.0f Hz (Ctrl-C stops the base and exits)", config.tree,
                    config.tick_hz)
        return runner.run(max_duration_s=max_duration_s)
