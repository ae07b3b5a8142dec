"""The simulator (DESIGN.md §6): a room from a semantic map and an occupancy map, the fake Kobuki
on a pseudo-terminal bumping into it, a ray-cast RGB-D camera, an articulated person who points,
and a user who speaks. The bundled worlds and scenarios live in ``vgpn_bt/sim/data``.
"""

from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent / "data"
WORLDS_DIR = DATA_DIR / "worlds"
SCENARIOS_DIR = DATA_DIR / "scenarios"


def bundled_scenarios() -> list[Path]:
    """The bundled scenario files, sorted by name."""
    return sorted(SCENARIOS_DIR.glob("*.yaml"))
