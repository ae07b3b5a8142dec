"""``vgpn bench [table1|table2|fig6|micro|all] [--json] [--plot DIR]``: the paper's evaluation
reproduced in the simulator (issue 9; :mod:`vgpn_bt.bench`)."""

from __future__ import annotations

import argparse
import importlib
import logging
from pathlib import Path

from vgpn_bt.cli import BadInput, CommandResult, add_command

logger = logging.getLogger(__name__)

EXPERIMENTS = ("table1", "table2", "fig6", "micro")


def register(subparsers: argparse._SubParsersAction) -> None:
    bench = add_command(subparsers, "bench", handler=bench_command,
                        help="reproduce the paper's experiments in the simulator")
    bench.add_argument("experiment", nargs="?", default="all", choices=(*EXPERIMENTS, "all"),
                       help="which experiment (default all)")
    bench.add_argument("--plot", metavar="DIR", help="write one figure per experiment here")
    bench.add_argument("--users", type=int, metavar="N", help="only the first N users")
    bench.add_argument("--tries", type=int, metavar="N",
                       help="tries / gestures per user (default: the paper's counts)")


def _run_one(name: str, args: argparse.Namespace, models: object) -> dict:
    from vgpn_bt.bench.users import USERS

    module = importlib.import_module(f"vgpn_bt.bench.{name}")
    users = USERS[: args.users] if args.users else USERS
    if name == "table1":
        options = {"users": users, "models": models}
        if args.tries:
            options["tries"] = args.tries
    elif name == "table2":
        options = {"users": users}
        if args.tries:
            options["gestures"] = args.tries
    elif name == "fig6":
        options = {"users": users, "models": models}
        if args.tries:
            options["gestures"] = args.tries
    else:
        options = {"quick": bool(args.tries)}
    logger.info("bench %s", name)
    return module.run(**options)


def bench_command(args: argparse.Namespace) -> CommandResult:
    from vgpn_bt.bench.rig import SharedModels

    if args.users is not None and not 1 <= args.users <= 5:
        raise BadInput(f"--users must be 1..5, got {args.users}")
    if args.tries is not None and args.tries < 1:
        raise BadInput(f"--tries must be >= 1, got {args.tries}")
    names = EXPERIMENTS if args.experiment == "all" else (args.experiment,)
    models = SharedModels()
    results: dict[str, dict] = {}
    texts = []
    figures = []
    for name in names:
        module = importlib.import_module(f"vgpn_bt.bench.{name}")
        result = _run_one(name, args, models)
        results[name] = result
        texts.append(f"== {name} ==\n{module.table(result)}")
        if args.plot:
            figures.append(str(module.plot(result, Path(args.plot))))
    payload: dict = dict(results)
    if figures:
        payload["figures"] = figures
        texts.append("figures: " + ", ".join(figures))
    return CommandResult(payload=payload, text="\n\n".join(texts), ok=True)
