"""Editing the flow is editing XML: a confirmation before moving, with no Python change."""

from pathlib import Path

import py_trees

TREES = Path(__file__).resolve().parents[2] / "trees"

S = py_trees.common.Status

CONFIRM = """<Sequence name="confirm_then_go">
          <Say name="ask" prompt="listening"/>
          <ListenForCommand name="hear_answer" transcript="{/confirm/answer}"/>
          <TranscriptIs name="said_yes" transcript="{/confirm/answer}" words="yes|yes please"/>
          <SubTree ID="NavigateWithRecovery" name="navigate"/>
        </Sequence>"""


def edited_vgpn():
    text = (TREES / "vgpn.xml").read_text()
    original = '<SubTree ID="NavigateWithRecovery" name="navigate"/>'
    assert text.count(original) == 1
    return text.replace(original, CONFIRM)


def test_the_robot_asks_and_moves_only_after_yes(make_harness, prompts):
    harness = make_harness(utterances=["go to the bed", "yes"], xml=edited_vgpn())
    harness.run_interaction()
    assert harness.reached("interaction/act/ask", S.SUCCESS)
    assert harness.value("/confirm/answer") == "yes"
    assert [kind for kind, _ in harness.navigation.goals] == ["goal"]
    assert harness.speaker.spoken == [prompts.text("listening"), prompts.text("arrived")]


def test_no_answer_no_motion(make_harness, prompts):
    harness = make_harness(utterances=["go to the bed", "no"], xml=edited_vgpn())
    harness.run_interaction()
    assert harness.reached("interaction/act/said_yes", S.FAILURE)
    assert harness.navigation.goals == []
    assert harness.speaker.spoken[0] == prompts.text("listening")
    assert "arrived" not in harness.value("/interaction/prompt_keys")


def test_the_shipped_tree_does_not_ask(make_harness):
    harness = make_harness(utterances=["go to the bed"])
    harness.run_interaction()
    assert [kind for kind, _ in harness.navigation.goals] == ["goal"]
    assert harness.value("/interaction/prompt_keys") == ["arrived"]
