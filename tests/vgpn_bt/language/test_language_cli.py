"""``vgpn parse`` through the real command: JSON on stdout and exit codes."""

import json
import subprocess
import sys

import pytest


def vgpn(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "vgpn_bt", *args],
        capture_output=True,
        text=True,
        timeout=90,
    )


@pytest.mark.timeout(120)
def test_understood_command_json():
    run = vgpn("parse", "go to that black chair", "--json")
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    assert data["ok"] is True and data["error"] is None
    assert data["canonical"] == "goto(chair, black, that)"
    assert data["instruction"] == {
        "action": "goto",
        "object": "chair",
        "attributes": ["black"],
        "demonstrative": "that",
        "direction": None,
        "amount": None,
        "unit": None,
    }
    assert data["shape"] == "V__ROOT(to__prep(obj__pobj(det__det,attr__amod)))"
    assert data["template"] == "goto-object-attributes"
    assert data["text"] == "go to that black chair"


@pytest.mark.timeout(120)
def test_not_understood_exits_1(tmp_path):
    words = tmp_path / "words.yaml"
    words.write_text("categories: [chair]\n", encoding="utf-8")
    run = vgpn("parse", "--json", "--vocabulary", str(words), "go", "to", "that", "giraffe")
    assert run.returncode == 1
    data = json.loads(run.stdout)
    assert data["ok"] is False and data["canonical"] is None and data["instruction"] is None
    assert "giraffe" in data["error"]


@pytest.mark.timeout(120)
def test_text_output_and_world_vocabulary(tmp_path):
    words = tmp_path / "words.yaml"
    words.write_text("categories: [fridge]\nattributes: [white]\n", encoding="utf-8")
    run = vgpn("parse", "--vocabulary", str(words), "go to that white fridge")
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines()[0] == "goto(fridge, white, that)"


@pytest.mark.timeout(120)
def test_a_motion_beyond_its_cap_gives_the_prompt_and_its_fields_in_json():
    run = vgpn("parse", "--json", "move back five meters")
    assert run.returncode == 1, run.stderr
    data = json.loads(run.stdout)
    assert (data["prompt"], data["prompt_fields"]) == (
        "too_far", {"motion": "back up", "limit": "2 meters"})


@pytest.mark.timeout(120)
def test_bad_vocabulary_file_exits_2(tmp_path):
    run = vgpn("parse", "--json", "--vocabulary", str(tmp_path / "none.yaml"), "stop")
    assert run.returncode == 2
    assert "none.yaml" in json.loads(run.stdout)["error"]


@pytest.mark.timeout(120)
@pytest.mark.parametrize(
    ("words", "amount"),
    [
        (["go forward -5 meters"], "-5"),
        (["go", "forward", "-5", "meters"], "-5"),
        (["turn left -90"], "-90"),
        (["go forward -five meters"], "-5"),
        (["--", "go", "forward", "-five", "meters"], "-5"),  # argparse: -five is no option
        (["go forward minus five meters"], "minus 5"),
        (["go forward - 5 meters"], "-5"),
        (["go forward +ten meters"], "+10"),
        (["go forward \u22125 meters"], "-5"),
    ],
)
def test_a_signed_amount_is_not_understood(words, amount):
    run = vgpn("parse", *words)
    assert run.returncode == 1, run.stderr
    assert run.stdout.startswith(f"not understood: signed amount '{amount}'")
