"""``vgpn kobuki ...`` through the real console entry point."""

import json
import os
import pwd
import stat
import subprocess
import sys

import pytest

from drivers.kobuki.driver import KobukiDriver
from drivers.kobuki.fake_firmware import FakeKobuki

HAND_BUILT_HEX = (
    "AA5534010F3412050201FEFF02019C640416A5030407D8DCDC050000000D0E07060100FEFF03000080FF7F"
    "00000B04000201000702BEEFD3"
)


def vgpn(*args, timeout=60, **kwargs):
    return subprocess.run([sys.executable, "-m", "vgpn_bt", *args], capture_output=True,
                          text=True, timeout=timeout, **kwargs)  # fmt: skip


def test_decode_prints_the_contract_json():
    result = vgpn("kobuki", "decode", "--json", "01 02", HAND_BUILT_HEX, "AA 55 03")
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    (frame,) = payload["frames"]
    assert frame["basic_sensor"]["battery_v"] == 16.5
    assert frame["basic_sensor"]["left_encoder"] == 65534
    assert frame["inertia"] == {"angle_deg": -90.0, "angle_rate_dps": 15.0}
    assert frame["gyro"] == {"frame_id": 7, "samples": [[1, -2, 3], [-32768, 32767, 0]]}
    assert frame["firmware_version"] == {"major": 1, "minor": 2, "patch": 0}
    assert frame["unknown_7"] == {"hex": "beef"}
    assert payload["stats"]["frames"] == 1
    assert payload["stats"]["checksum_errors"] == 0
    assert payload["stats"]["bytes_discarded"] == 5


def test_decode_bad_hex_names_the_argument_and_offset():
    result = vgpn("kobuki", "decode", "AA 55", "03 0Z")
    assert result.returncode == 2
    assert "argument 2" in result.stderr and "'Z' at character 5" in result.stderr


def test_monitor_wrong_port_exits_2_and_says_what_to_do(tmp_path):
    port = str(tmp_path / "ttyUSB9")
    result = vgpn("kobuki", "monitor", port, "--json", "--duration", "1")
    assert result.returncode == 2
    assert port in json.loads(result.stdout)["error"] and "plugged in" in result.stderr


def test_monitor_prints_state_and_pose_lines():
    with FakeKobuki() as fake:
        result = vgpn("kobuki", "monitor", fake.port, "--json", "--duration", "1.2",
                      "--period", "0.5")  # fmt: skip
    assert result.returncode == 0, result.stderr
    lines = [json.loads(line) for line in result.stdout.splitlines()]
    states = [line["state"] for line in lines if line.get("event") == "ConnectionEvent"]
    assert states[:3] == ["connecting", "identifying", "streaming"]
    poses = [line for line in lines if "pose" in line]
    assert poses and poses[-1]["state"] == "streaming" and poses[-1]["frames"] > 10
    assert poses[-1]["battery_v"] == pytest.approx(16.4)


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to drop to another user")
def test_permission_denied_advises_dialout():
    # A forked child drops to "nobody" and opens a root-only pty, like a user not in dialout.
    nobody = pwd.getpwnam("nobody")
    with FakeKobuki() as fake:
        os.chmod(fake.slave_name, stat.S_IRUSR | stat.S_IWUSR)
        read_end, write_end = os.pipe()
        child = os.fork()
        if child == 0:  # pragma: no cover - runs in the child
            message = b"opened"
            try:
                os.setgid(nobody.pw_gid)
                os.setuid(nobody.pw_uid)
                KobukiDriver(fake.slave_name).start().stop()
            except Exception as error:  # noqa: BLE001 - reported to the parent
                message = f"{type(error).__name__}: {error}".encode()
            os.write(write_end, message)
            os._exit(0)
        os.close(write_end)
        os.waitpid(child, 0)
        with os.fdopen(read_end, "rb") as pipe:
            message = pipe.read().decode()
    assert message.startswith("PortPermissionDenied"), message
    assert fake.slave_name in message and "sudo usermod -aG dialout $USER" in message


def test_sim_prints_the_port_and_serves_frames():
    process = subprocess.Popen([sys.executable, "-m", "vgpn_bt", "kobuki", "sim", "--json",
                                "--duration", "3"], stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        port = json.loads(process.stdout.readline())["port"]
        import serial

        with serial.Serial(port, 115200, timeout=0.5) as link:
            data = link.read(400)
        assert b"\xaa\x55\x4d\x01\x0f" in data
    finally:
        process.wait(timeout=10)
    assert process.returncode == 0


def test_monitor_refuses_incompatible_firmware():
    with FakeKobuki(firmware_version=(2, 0, 0)) as fake:
        result = vgpn("kobuki", "monitor", fake.port, "--duration", "3", "--period", "0.3")
    assert result.returncode == 1
    assert "firmware 2.0.0" in result.stderr and fake.port in result.stderr


def test_sim_rejects_a_bad_firmware_version():
    result = vgpn("kobuki", "sim", "--firmware", "one.two", "--duration", "0.1")
    assert result.returncode == 2 and "MAJOR.MINOR.PATCH" in result.stderr
