"""The robot-mode machine beside the tree."""

import pytest
from transitions import MachineError

from vgpn_bt.runtime.mode import STATES, RobotMode


def test_the_whole_lifecycle():
    changes = []
    mode = RobotMode(on_change=lambda before, after, reason: changes.append((before, after)))
    assert mode.state == "booting"
    for trigger in ("start", "interact", "navigate", "arrive", "idle", "navigate", "estop",
                    "clear", "fail", "recover", "shutdown"):
        getattr(mode, trigger)()
    assert changes == [
        ("booting", "ready"), ("ready", "interacting"), ("interacting", "navigating"),
        ("navigating", "interacting"), ("interacting", "ready"), ("ready", "navigating"),
        ("navigating", "estop"), ("estop", "ready"), ("ready", "fault"), ("fault", "ready"),
        ("ready", "shutdown"),
    ]
    assert [(before, after) for before, after, _ in mode.history] == changes


def test_no_motion_from_estop_or_fault_and_nothing_after_shutdown():
    mode = RobotMode()
    mode.start()
    mode.estop()
    assert not mode.may_navigate() and not mode.may_interact()
    with pytest.raises(MachineError):
        mode.navigate()
    mode.fail()
    assert mode.state == "fault" and not mode.may_clear()
    mode.shutdown()
    for trigger in ("start", "recover", "fail", "estop", "shutdown"):
        assert not getattr(mode, f"may_{trigger}")()
    assert set(STATES) == {"booting", "ready", "interacting", "navigating", "estop", "fault",
                           "shutdown"}


def test_debounced_health_tolerates_a_blip_not_a_loss():
    from vgpn_bt.runtime.health import DebouncedHealth

    now = [0.0]
    state = {"ok": True}
    health = DebouncedHealth(lambda: state["ok"], grace_s=0.5, clock=lambda: now[0])
    assert health()
    state["ok"] = False
    now[0] = 0.1
    assert health()  # a blip
    now[0] = 0.3
    assert health()
    state["ok"] = True
    assert health()
    state["ok"] = False
    now[0] = 1.0
    assert health()
    now[0] = 1.6
    assert not health()  # lost for longer than the grace
