"""Run a scenario in the simulator with the same runtime and tree as the real robot
(DESIGN.md §6): the fake Kobuki firmware on a pty driven by the real driver, the rendered
camera, the simulated user's voice through the real wake-word and STT path (or ``--text``).

:func:`run_scenario` returns the ``vgpn sim`` JSON (DESIGN.md §5) and fills the output folder:
``sim.log``, ``result.json``, ``ticks.jsonl`` (tick-by-tick snapshots), ``tts/`` (the robot's
prompts as WAVs), ``user/`` (the user's utterances) and one PNG per interaction.
"""

from __future__ import annotations

import json
import logging
import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees

from vgpn_bt.behaviours.loader import load_tree
from vgpn_bt.behaviours.nodes import build_registry
from vgpn_bt.behaviours.services import Services
from vgpn_bt.config import DEFAULT_TREE
from vgpn_bt.navigation.service import NavigationService
from vgpn_bt.runtime.health import base_streaming
from vgpn_bt.runtime.localization import ServiceLocalization
from vgpn_bt.runtime.mode import RobotMode
from vgpn_bt.runtime.runner import TreeRunner, check_tree_file
from vgpn_bt.runtime.speech_input import (
    ListenerSpeechInput,
    QueuedAudio,
    TextSpeechInput,
    hearing_vocabulary,
)
from vgpn_bt.world.frames import Pose2D

logger = logging.getLogger(__name__)
# transitions logs every state callback at INFO; the runner already logs what changed.
logging.getLogger("transitions").setLevel(logging.WARNING)

#: Wall-clock seconds one turn may take (wake, listen, look, drive) before it is given up.
TURN_TIMEOUT_S = 120.0


@dataclass
class _Turn:
    index: int
    turn: Any
    start_id: int
    started: float
    path: list[tuple[float, float, float]] = field(default_factory=list)


def _bb(key: str, default: Any = None) -> Any:
    value = py_trees.blackboard.Blackboard.storage.get(key, default)
    return default if value is None else value


def _ms(*keys: str) -> float:
    return round(sum(float(_bb(key, 0.0)) for key in keys), 2)


class ScenarioDirector:
    """Plays a scenario's turns against the running tree, one after the other, and records
    each interaction from the blackboard when the tree is back to waiting for the wake word.

    Args:
        world: the ``SimWorld``.
        speech: ``TextSpeechInput`` (``--text``) or ``QueuedAudio`` (the user's voice).
        prompts: the prompt catalogue (to match ``expect: prompt``).
        waiting_node: the tree's WaitForWakeWord node.
        out_dir: where the PNGs go.
    """

    def __init__(self, world: Any, speech: Any, *, prompts: Any, waiting_node: Any,
                 out_dir: Path | None) -> None:
        self.world = world
        self.speech = speech
        self.prompts = prompts
        self.waiting_node = waiting_node
        self.out_dir = out_dir
        self.turns = list(world.scenario.turns)
        self.records: list[dict[str, Any]] = []
        self._current: _Turn | None = None
        self._next = 0

    def poll(self) -> bool:
        """Called after every tick. Returns True when every turn is recorded."""
        now = time.monotonic()
        current = self._current
        if current is not None:
            current.path.append(tuple(self.world.true_pose()))
            finished = (
                int(_bb("/interaction/id", 0)) > current.start_id
                and self.waiting_node.status == py_trees.common.Status.RUNNING
            )
            if finished or now - current.started > TURN_TIMEOUT_S:
                self.records.append(self._record(current, timed_out=not finished))
                self._current = None
        if self._current is None:
            if self._next >= len(self.turns):
                return True
            if self.waiting_node.status == py_trees.common.Status.RUNNING:
                self._begin(self._next)
                self._next += 1
        return False

    def _begin(self, index: int) -> None:
        turn = self.turns[index]
        self.world.begin_turn(turn)
        if isinstance(self.speech, TextSpeechInput):
            self.speech.say(turn.say)
        else:
            self.speech.play(self.world.user.chunks(turn.say))
        logger.info("turn %d: the user says %r", index + 1, turn.say)
        self._current = _Turn(index=index, turn=turn, start_id=int(_bb("/interaction/id", 0)),
                              started=time.monotonic())

    def _record(self, current: _Turn, *, timed_out: bool) -> dict[str, Any]:
        woke = int(_bb("/interaction/id", 0)) > current.start_id
        target = _bb("/target/target") if woke else None
        pointing = _bb("/pointing/result") if woke else None
        x, y, theta = self.world.true_pose()
        timings = {
            "stt": _ms("/speech/stt_ms"),
            "pointing": _ms("/perception/capture_ms", "/pointing/ms"),
            "other": _ms("/command/parse_ms", "/target/decide_ms"),
        }
        timings["total"] = round(sum(timings.values()), 2)
        record = {
            "utterance": current.turn.say,
            "transcript": _bb("/speech/transcript") if woke else None,
            "canonical": _bb("/command/canonical") if woke else None,
            "pointing_used": bool(_bb("/pointing/used", False)) if woke else False,
            "target": {
                "object": getattr(target, "object_id", None),
                "x": None if target is None else round(float(target.x), 3),
                "y": None if target is None else round(float(target.y), 3),
            },
            "arrived": woke and _bb("/navigation/result") == "arrived",
            "final_pose": [round(x, 3), round(y, 3), round(theta, 3)],
            "prompts": list(_bb("/interaction/prompts", [])) if woke else [],
            "timings_ms": timings,
            "expect_met": None,
        }
        record["expect_met"] = self._expect_met(current.turn.expect, record, target,
                                                woke and not timed_out)
        if timed_out:
            logger.warning("turn %d timed out (woke: %s)", current.index + 1, woke)
        self._plot(current, record, target, pointing)
        return record

    def _expect_met(self, expect: Any, record: dict, target: Any, completed: bool) -> bool | None:
        if expect is None:
            return None if completed else False
        if not completed:
            return False
        checks = []
        if expect.object is not None:
            checks.append(record["target"]["object"] == expect.object)
        if expect.point is not None:
            checks.append(
                target is not None
                and math.dist((target.x, target.y), expect.point) <= expect.tolerance_m
            )
        if expect.canonical is not None:
            checks.append(record["canonical"] == expect.canonical)
        if expect.prompt is not None:
            checks.append(expect.prompt in _bb("/interaction/prompt_keys", []))
        return all(checks)

    def _plot(self, current: _Turn, record: dict, target: Any, pointing: Any) -> None:
        if self.out_dir is None:
            return
        from vgpn_bt.sim.plot import plot_interaction

        person = self.world.scenario.person
        plot_interaction(
            self.out_dir / f"interaction_{current.index + 1:02d}.png",
            semantic_map=self.world.semantic_map,
            occupancy=self.world.occupancy,
            robot_path=current.path,
            robot_pose=record["final_pose"],
            person=None if person is None else person.position,
            ray_origin=None if pointing is None else pointing.ray_origin,
            ray_direction=None if pointing is None else pointing.ray_direction,
            floor_point=None if pointing is None else tuple(pointing.floor_point),
            candidate_ids=getattr(target, "candidates", ()) or (),
            target_id=getattr(target, "object_id", None),
            target_point=None if target is None else (target.x, target.y),
            title=f"{current.turn.say!r} -> {record['canonical']}",
        )


def run_scenario(
    scenario_path: str | Path,
    *,
    tree: str | Path = DEFAULT_TREE,
    text: bool = False,
    out_dir: str | Path | None = None,
    estimator: str = "oracle",
    rate_hz: float = 20.0,
) -> dict[str, Any]:
    """Run one scenario end to end.

    Args:
        scenario_path: the scenario YAML (DESIGN.md §4).
        tree: the tree file to run.
        text: skip audio (the utterance goes straight to the parser).
        out_dir: the output folder (None: no files).
        estimator: pose backend: "oracle" (the renderer's true keypoints) or a network.
        rate_hz: tick rate.

    Returns:
        ``{"interactions": [...]}`` as DESIGN.md §5 specifies.

    Raises:
        vgpn_bt.sim.scenario.ScenarioError, TreeFileError, MapError: bad input files.
    """
    from drivers.kobuki.driver import KobukiDriver
    from vgpn_bt import decision
    from vgpn_bt.language.parser import CommandParser
    from vgpn_bt.navigation.costmap import Costmap
    from vgpn_bt.perception.estimator import OracleEstimator, create_estimator
    from vgpn_bt.pointing import estimate_pointing
    from vgpn_bt.sim.scenario import load_scenario
    from vgpn_bt.sim.world import SimWorld
    from vgpn_bt.speech.prompts import PromptCatalogue
    from vgpn_bt.speech.tts import Speaker

    scenario = load_scenario(scenario_path)
    # Check the tree first: a bad tree file fails before any device starts or file is written.
    if "WaitForWakeWord" not in check_tree_file(tree):
        raise ValueError(f"{tree} has no WaitForWakeWord node: the simulator cannot talk to it")
    out = None if out_dir is None else Path(out_dir)
    handler = None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(out / "sim.log", mode="w", encoding="utf-8")
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        logging.getLogger().addHandler(handler)
        if logging.getLogger().level > logging.INFO:
            logging.getLogger().setLevel(logging.INFO)
    py_trees.blackboard.Blackboard.clear()
    world = SimWorld.from_scenario(scenario, tts_dir=None if out is None else out / "user")
    driver = KobukiDriver(world.port)
    executor = ThreadPoolExecutor(max_workers=4, thread_name_prefix="vgpn-worker")
    navigation = None
    listener = None
    feed: Any = None
    try:
        driver.start()
        driver.wait_until_streaming(timeout=5.0)
        driver.reset_odometry()
        semantic_map = world.semantic_map
        vocabulary = semantic_map.vocabulary()
        costmap = Costmap.from_occupancy(world.occupancy)
        navigation = NavigationService(
            driver, costmap, initial_pose=Pose2D(*scenario.robot_pose),
            objects=semantic_map.objects,
        ).start()
        localization = ServiceLocalization(navigation.pose)
        if text:
            speech: Any = TextSpeechInput()
            feed = speech
        else:
            from vgpn_bt.speech.listener import Listener
            from vgpn_bt.speech.recognizer import SpeechRecognizer

            feed = QueuedAudio()
            listener = Listener(feed, SpeechRecognizer(vocabulary=hearing_vocabulary(vocabulary)))
            listener.start()
            speech = ListenerSpeechInput(listener)
        prompts = PromptCatalogue.load()
        if estimator == "oracle":
            pose_estimator = OracleEstimator(world.camera.true_people)
        else:
            pose_estimator = create_estimator(estimator)
        parser = CommandParser(vocabulary=vocabulary)
        parser.parse("stop")  # load the language model now, not in the first command's timing
        services = Services(
            executor=executor,
            speech=speech,
            parser=parser,
            # The simulated robot's voice: synthesised into the output folder, not played.
            speaker=Speaker(cache_dir=None if out is None else out / "tts", play=False,
                            listener=listener),
            prompts=prompts,
            camera=world.camera,
            estimator=pose_estimator,
            pointing=estimate_pointing,
            T_base_camera=world.camera.T_base_camera,
            decision=decision,
            semantic_map=semantic_map,
            costmap=costmap,
            navigation=navigation,
            base=driver,
            localization=localization,
            mode=RobotMode(),
            health={"base": base_streaming(driver)},
        )
        loaded = load_tree(tree, build_registry(services))
        waiting = next(
            node for node in loaded.root.iterate() if type(node).__name__ == "WaitForWakeWord"
        )
        runner = TreeRunner(loaded, services=services, rate_hz=rate_hz,
                            snapshot_path=None if out is None else out / "ticks.jsonl")
        director = ScenarioDirector(world, feed, prompts=prompts, waiting_node=waiting,
                                    out_dir=out)
        runner.setup()
        reason = runner.run(until=director.poll,
                            max_duration_s=TURN_TIMEOUT_S * (len(scenario.turns) + 1))
        logger.info("scenario %s ended: %s", scenario.name, reason)
        result = {"interactions": director.records}
    finally:
        if listener is not None:
            feed.close()
            listener.stop()
        if navigation is not None:
            navigation.stop()
        driver.stop()
        world.close()
        executor.shutdown(wait=False, cancel_futures=True)
        if handler is not None:
            logging.getLogger().removeHandler(handler)
            handler.close()
    if out is not None:
        (out / "result.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return result
