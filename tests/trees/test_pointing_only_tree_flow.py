"""trees/pointing_only.xml tick by tick: voice only triggers, the target is always P."""

import math

import py_trees

S = py_trees.common.Status


def test_target_is_the_floor_point_whatever_was_said(make_harness):
    harness = make_harness("pointing_only.xml", utterances=["go to that chair"])
    harness.scene.point_at("chair_2", error_deg=(10, 5))
    harness.run_interaction()
    target = harness.value("/target/target")
    assert target.kind == "point" and target.object_id is None
    assert (target.x, target.y) == harness.value("/pointing/floor_point")
    assert math.dist((target.x, target.y), (3.4, 2.3)) > 0.3  # where the arm pointed, not the chair
    assert harness.value("/command/instruction") is None  # the words were never parsed
    assert harness.value("/pointing/used") is True
    assert harness.value("/interaction/prompt_keys") == ["arrived"]


def test_pointing_is_estimated_even_for_a_unique_object(make_harness):
    harness = make_harness("pointing_only.xml", utterances=["go to that door"], world="scene1",
                           robot_pose=(1.0, 2.5, 0.0), person=(3.5, 3.2))
    harness.scene.point_at("door_1")
    harness.run_interaction()
    assert harness.value("/pointing/used") is True
    assert harness.value("/target/target").kind == "point"


def test_keeps_estimating_then_says_cant_see_you(make_harness):
    harness = make_harness("pointing_only.xml", utterances=["go to that chair"], person=None)
    harness.run_interaction()
    assert harness.reached("interaction/keep_estimating", S.FAILURE)
    capture = harness.statuses("interaction/pointing/capture")
    starts = sum(
        1 for before, after in zip([S.INVALID, *capture], capture, strict=False)
        if before != S.RUNNING and after == S.RUNNING
    )
    assert starts == 3
    assert harness.speaker.spoken == ["Sorry, I can't see you!"]
    assert harness.navigation.goals == []
