"""``vgpn sim SCENARIO.yaml`` and ``vgpn demo``: the simulator, end to end (DESIGN.md §5, §6)."""

from __future__ import annotations

import argparse
import logging
import math
from pathlib import Path
from typing import TYPE_CHECKING

from vgpn_bt.cli import BadInput, CommandFailed, CommandResult, add_command

if TYPE_CHECKING:
    from vgpn_bt.config import RobotConfig

logger = logging.getLogger(__name__)

SCENARIOS = Path(__file__).resolve().parent.parent / "sim" / "data" / "scenarios"


def register(subparsers: argparse._SubParsersAction) -> None:
    sim = add_command(subparsers, "sim", handler=sim_command,
                      help="run one scenario in the simulator with the real runtime and tree")
    sim.add_argument("scenario", metavar="SCENARIO.yaml")
    _common(sim, default_out=None)
    demo = add_command(subparsers, "demo", handler=demo_command,
                       help="run every bundled scenario in the simulator and print a table")
    _common(demo, default_out="out/demo")
    demo.add_argument("--only", nargs="+", metavar="NAME",
                      help="run only these bundled scenarios (file names without .yaml)")


def _common(parser: argparse.ArgumentParser, *, default_out: str | None) -> None:
    parser.add_argument("--config", metavar="CONFIG.yaml",
                        help="the robot config: speed limits, speech, camera mount, tree, tick "
                        "rate (default config/turtlebot2.yaml; the scenario sets the world and "
                        "the start pose)")
    parser.add_argument("--tree", metavar="FILE", help="tree file (default: the config's)")
    parser.add_argument("--text", action="store_true",
                        help="skip audio: the utterance goes straight to the parser")
    parser.add_argument("--out", metavar="DIR", default=default_out,
                        help="output folder for the log, JSON, WAVs and PNGs"
                        + (f" (default {default_out})" if default_out else ""))
    parser.add_argument("--estimator", default="oracle",
                        help="pose backend: oracle (default) or openpose-mobilenet")
    parser.add_argument("--rate", type=float, metavar="HZ",
                        help="tick rate (default: the config's tree.tick_hz)")


def _config(args: argparse.Namespace) -> RobotConfig:
    """The robot config the simulator runs with (``--config``, else the bundled TurtleBot 2)."""
    from vgpn_bt.config import ConfigError, load_config
    from vgpn_bt.runtime.assembly import DEFAULT_CONFIG

    try:
        return load_config(args.config or DEFAULT_CONFIG)
    except ConfigError as error:
        raise BadInput(str(error)) from None


def _check_rate(args: argparse.Namespace) -> None:
    """``--rate`` is a positive number of Hz (checked before any scenario is loaded)."""
    if args.rate is not None and not (math.isfinite(args.rate) and args.rate > 0):
        raise BadInput(f"--rate: expected a positive number of Hz, got {args.rate:g}")


def _run(path: Path, args: argparse.Namespace, out: Path | None, config: RobotConfig) -> dict:
    """Run one scenario; every bad input file is a BadInput naming that file."""
    from vgpn_bt.behaviours.loader import TreeFileError
    from vgpn_bt.cli.speech import unsayable_word
    from vgpn_bt.runtime.simulation import run_scenario
    from vgpn_bt.sim.scenario import ScenarioError, load_scenario
    from vgpn_bt.speech.dictionary import MissingPronunciation
    from vgpn_bt.speech.grammar import GrammarError
    from vgpn_bt.world.occupancy import MapError
    from vgpn_bt.world.semantic_map import SemanticMapError

    try:
        return run_scenario(path, config=config, tree=args.tree, text=args.text, out_dir=out,
                            estimator=args.estimator, rate_hz=args.rate)
    except (ScenarioError, TreeFileError, MapError, SemanticMapError) as error:
        raise BadInput(str(error)) from None
    except (MissingPronunciation, GrammarError) as error:  # audio mode: the world's words
        raise unsayable_word(error, semantic_map=load_scenario(path).world,
                             wake_phrase=config.wake_phrase,
                             wake_phrase_field=f"{config.path}: speech.wake_phrase") from None


def _passed(result: dict) -> bool:
    interactions = result["interactions"]
    return bool(interactions) and all(i["expect_met"] is not False for i in interactions)


def _fmt(value: object) -> str:
    return "-" if value is None or value == "" else str(value)


def table(rows: list[tuple[str, dict]]) -> str:
    """The demo table: one line per interaction."""
    header = ("scenario", "utterance", "transcript", "instruction", "pointing", "target",
              "arrived", "prompts", "stt/pointing/other ms", "ok")
    lines = [header]
    for name, result in rows:
        for item in result["interactions"]:
            target = item["target"]
            where = target["object"] or (
                None if target["x"] is None else f"({target['x']:.2f}, {target['y']:.2f})"
            )
            timings = item["timings_ms"]
            lines.append((
                name, item["utterance"], _fmt(item["transcript"]), _fmt(item["canonical"]),
                "yes" if item["pointing_used"] else "no", _fmt(where),
                "yes" if item["arrived"] else "no", " / ".join(item["prompts"]) or "-",
                f"{timings['stt']:.0f}/{timings['pointing']:.0f}/{timings['other']:.0f}",
                {True: "PASS", False: "FAIL", None: "-"}[item["expect_met"]],
            ))
    widths = [max(len(str(row[i])) for row in lines) for i in range(len(header))]
    return "\n".join(
        "  ".join(str(cell).ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip()
        for row in lines
    )


def sim_command(args: argparse.Namespace) -> CommandResult:
    from vgpn_bt.runtime.assembly import describe

    path = Path(args.scenario)
    if not path.is_file():
        raise BadInput(f"{path}: no such scenario file")
    _check_rate(args)
    config = _config(args)
    result = _run(path, args, None if args.out is None else Path(args.out), config)
    text = f"{describe(config)}\n\n{table([(path.stem, result)])}"
    return CommandResult(payload=result, text=text, ok=_passed(result))


def demo_command(args: argparse.Namespace) -> CommandResult:
    from vgpn_bt.runtime.assembly import describe

    paths = sorted(SCENARIOS.glob("*.yaml"))
    if args.only:
        known = {p.stem: p for p in paths}
        missing = sorted(set(args.only) - set(known))
        if missing:
            raise BadInput(f"no bundled scenario {', '.join(missing)} (have: {', '.join(known)})")
        paths = [known[name] for name in args.only]
    if not paths:
        raise CommandFailed(f"no bundled scenarios in {SCENARIOS}")
    _check_rate(args)
    config = _config(args)
    out = Path(args.out)
    scenarios = []
    rows = []
    for path in paths:
        logger.info("demo: %s", path.stem)
        result = _run(path, args, out / path.stem, config)
        passed = _passed(result)
        scenarios.append({"scenario": path.stem, "passed": passed, **result})
        rows.append((path.stem, result))
    passed = sum(1 for s in scenarios if s["passed"])
    failed = len(scenarios) - passed
    text = (f"{describe(config)}\n\n{table(rows)}\n\n"
            f"{passed} passed, {failed} failed; plots in {out}/")
    return CommandResult(payload={"config": str(config.path), "scenarios": scenarios,
                                  "passed": passed, "failed": failed},
                         text=text, ok=failed == 0)
