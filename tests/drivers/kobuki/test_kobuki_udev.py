"""The shipped udev rule: valid key syntax and the properties of fact sheet §1."""

import re
from pathlib import Path

import drivers.kobuki

RULE = Path(drivers.kobuki.__file__).parent / "60-kobuki.rules"
TOKEN = re.compile(
    r'^(?P<key>[A-Z]+)(\{(?P<attr>[^}]+)\})?(?P<op>==|!=|\+=|:=|=)"(?P<value>[^"]*)"$'
)


def rule_tokens():
    lines = [line for line in RULE.read_text().splitlines() if line and not line.startswith("#")]
    assert len(lines) == 1
    tokens = [token.strip() for token in lines[0].split(",")]
    parsed = [TOKEN.match(token) for token in tokens]
    assert all(parsed), [t for t, m in zip(tokens, parsed, strict=True) if not m]
    return {(m["key"], m["attr"], m["op"]): m["value"] for m in parsed}


def test_rule_matches_the_kobuki_ftdi_and_sets_the_port_up():
    tokens = rule_tokens()
    assert tokens[("SUBSYSTEM", None, "==")] == "tty"
    assert tokens[("ATTRS", "idVendor", "==")] == "0403"
    assert tokens[("ATTRS", "idProduct", "==")] == "6001"
    assert tokens[("ATTRS", "serial", "==")] == "kobuki*"
    assert tokens[("SYMLINK", None, "+=")] == "kobuki"
    assert tokens[("GROUP", None, ":=")] == "dialout"
    assert tokens[("MODE", None, ":=")] == "0666"
    assert tokens[("ATTR", "device/latency_timer", "=")] == "1"
