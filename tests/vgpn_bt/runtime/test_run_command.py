"""`vgpn run`: a bad config is bad input (exit 2); a missing device fails cleanly (exit 1)."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
WORLD = ROOT / "vgpn_bt" / "sim" / "data" / "worlds" / "scene1.yaml"


def vgpn(*args):
    return subprocess.run([sys.executable, "-m", "vgpn_bt", *args], capture_output=True,
                          text=True, timeout=120, cwd=ROOT)


def test_bad_config_is_bad_input(tmp_path):
    config = tmp_path / "robot.yaml"
    config.write_text(f"world: {{semantic_map: {WORLD}}}\ntree: {{tick_hz: 0}}\n")
    result = vgpn("run", str(config), "--json")
    assert result.returncode == 2
    assert json.loads(result.stdout)["error"].startswith(f"{config}: tree.tick_hz:")


def test_missing_base_fails_naming_the_port(tmp_path):
    config = tmp_path / "robot.yaml"
    config.write_text(f"base: {{port: {tmp_path}/no-kobuki}}\nworld: {{semantic_map: {WORLD}}}\n")
    result = vgpn("run", str(config), "--json")
    assert result.returncode == 1
    error = json.loads(result.stdout)["error"]
    assert error.startswith(f"Kobuki on {tmp_path}/no-kobuki:")
