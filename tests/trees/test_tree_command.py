"""`vgpn tree check / render / model / nodes` through the console command."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def vgpn(*args):
    return subprocess.run([sys.executable, "-m", "vgpn_bt", *args], capture_output=True,
                          text=True, timeout=120, cwd=ROOT)


def test_check_the_shipped_trees():
    result = vgpn("tree", "check", "trees/vgpn.xml", "trees/pointing_only.xml", "--json")
    assert result.returncode == 0, result.stderr
    files = json.loads(result.stdout)["files"]
    assert [f["model_current"] for f in files] == [True, True]
    assert files[0]["nodes"] > 40


def test_check_a_broken_tree_names_file_line_and_tag(tmp_path):
    tree = tmp_path / "broken.xml"
    tree.write_text('<root><BehaviorTree ID="T">\n<Sequence name="s">\n<Say prompt="arrived"/>'
                    '\n</Sequence></BehaviorTree></root>')
    result = vgpn("tree", "check", str(tree))
    assert result.returncode == 2
    assert f"{tree}:3: <Say> has no name attribute" in result.stderr


def test_render_ascii_and_png(tmp_path):
    ascii_ = vgpn("tree", "render", "trees/pointing_only.xml")
    assert ascii_.returncode == 0
    assert "interaction/keep_estimating" in ascii_.stdout
    png = tmp_path / "tree.png"
    result = vgpn("tree", "render", "trees/vgpn.xml", "--out", str(png))
    assert result.returncode == 0, result.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_model_and_nodes(tmp_path):
    tree = tmp_path / "t.xml"
    tree.write_text('<root><BehaviorTree ID="T"><Stop name="s"/></BehaviorTree></root>\n')
    assert vgpn("tree", "check", str(tree), "--json").returncode == 0
    assert json.loads(vgpn("tree", "check", str(tree), "--json").stdout)["files"][0][
        "model_current"] is False
    assert vgpn("tree", "model", "--write", str(tree)).returncode == 0
    assert '<Action ID="Navigate">' in tree.read_text()
    assert json.loads(vgpn("tree", "check", str(tree), "--json").stdout)["files"][0][
        "model_current"] is True
    nodes = json.loads(vgpn("tree", "nodes", "--json").stdout)["nodes"]
    say = next(node for node in nodes if node["tag"] == "Say")
    assert say["params"][0]["name"] == "prompt"
    assert {port["key"] for port in say["ports"]} >= {"/interaction/prompts"}
