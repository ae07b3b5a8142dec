"""The `vgpn` command's exit-code contract (DESIGN.md §5), through the real console script."""

import subprocess
import sys


def run_vgpn(*args):
    return subprocess.run(
        [sys.executable, "-m", "vgpn_bt", *args], capture_output=True, text=True, timeout=60
    )


def test_help_exits_zero():
    result = run_vgpn("--help")
    assert result.returncode == 0
    assert "COMMAND" in result.stdout


def test_unknown_command_is_bad_usage():
    result = run_vgpn("fly-to-the-moon")
    assert result.returncode == 2
    assert "invalid choice" in result.stderr
