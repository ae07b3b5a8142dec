"""Hostile tree files: each is refused with a one-line TreeFileError (file, line, what is wrong),
and ``vgpn tree check`` exits 2 with that line, never a traceback or a hang."""

import subprocess
import sys
from pathlib import Path

import py_trees
import pytest

from vgpn_bt.behaviours.loader import MAX_DEPTH, MAX_NODES, TreeFileError, load_tree
from vgpn_bt.behaviours.nodes import build_registry

ROOT = Path(__file__).resolve().parents[3]
ONE_NODE = '<root><BehaviorTree ID="M"><Say name="café" prompt="listening"/></BehaviorTree></root>'


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def fan_out(levels: int) -> str:
    """Each of ``levels`` trees instantiates the next one twice: 2**levels leaves in ~4 kB."""
    trees = [
        f'<BehaviorTree ID="T{level}"><Sequence name="s">'
        f'<SubTree ID="T{level + 1}" name="a"/><SubTree ID="T{level + 1}" name="b"/>'
        "</Sequence></BehaviorTree>"
        for level in range(levels)
    ]
    leaf = f'<BehaviorTree ID="T{levels}"><Stop name="x"/></BehaviorTree>'
    return '<root main_tree_to_execute="T0">\n' + "\n".join([*trees, leaf]) + "\n</root>"


def deep(levels: int) -> str:
    """``levels`` nested Inverters around a Stop: a tree ``levels + 1`` deep."""
    inverters = "".join(f'<Inverter name="i{level}">' for level in range(levels))
    return (f'<root><BehaviorTree ID="M">{inverters}<Stop name="s"/>'
            + "</Inverter>" * levels + "</BehaviorTree></root>")


def subtree_chain(levels: int) -> str:
    """Each of ``levels`` trees is only a SubTree of the next: deep nesting without nodes."""
    trees = [f'<BehaviorTree ID="T{level}"><SubTree ID="T{level + 1}" name="a"/></BehaviorTree>'
             for level in range(levels)]
    leaf = f'<BehaviorTree ID="T{levels}"><Stop name="x"/></BehaviorTree>'
    return '<root main_tree_to_execute="T0">\n' + "\n".join([*trees, leaf]) + "\n</root>"


BAD_FILES = {
    # name: (bytes, the message's expected text after "<file>:")
    "fan_out.xml": (fan_out(30).encode(),
                    f"larger than {MAX_NODES} nodes (SubTree chain T0 -> T1 -> T2"),
    "deep.xml": (deep(3000).encode(), f"1: <Inverter> nests the tree deeper than {MAX_DEPTH}"),
    "subtree_chain.xml": (subtree_chain(3000).encode(),
                          f"<SubTree> nests the tree deeper than {MAX_DEPTH} levels (SubTree"),
    "empty_root.xml": (b"<root/>", "1: <root> holds no <BehaviorTree>"),
    "latin1.xml": (b"<root>\n" + ONE_NODE.encode("latin-1"),
                   "2: is not UTF-8: byte 0xe9 at byte offset 48"),
    "latin1_declared.xml": (b'<?xml version="1.0" encoding="ISO-8859-1"?>\n'
                            + ONE_NODE.encode("latin-1"), "1: declares encoding 'ISO-8859-1'"),
    "utf16.xml": (('<?xml version="1.0" encoding="UTF-16"?>\n' + ONE_NODE).encode("utf-16"),
                  "1: holds a NUL byte at byte offset 3 (UTF-16 or UTF-32?)"),
}


@pytest.mark.parametrize("name", BAD_FILES)
def test_bad_tree_file_is_one_tree_file_error(tmp_path, name):
    data, expected = BAD_FILES[name]
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(TreeFileError) as raised:
        load_tree(path, build_registry())
    message = str(raised.value)
    assert message.startswith(f"{path}:")
    assert expected in message
    assert "\n" not in message


def test_utf8_with_a_byte_order_mark_and_a_utf8_declaration_builds(tmp_path):
    path = tmp_path / "declared.xml"
    path.write_bytes(b'\xef\xbb\xbf<?xml version="1.0" encoding="UTF-8"?>\n' + ONE_NODE.encode())
    assert load_tree(path, build_registry()).root.name == "café"


def test_a_tree_just_inside_the_depth_cap_builds(tmp_path):
    path = tmp_path / "deep.xml"
    path.write_text(deep(MAX_DEPTH - 1))
    assert load_tree(path, build_registry()).root.name == "i0"


@pytest.mark.parametrize("name", BAD_FILES)
def test_tree_check_exits_2_with_one_line(tmp_path, name):
    data, expected = BAD_FILES[name]
    path = tmp_path / name
    path.write_bytes(data)
    result = subprocess.run([sys.executable, "-m", "vgpn_bt", "tree", "check", str(path)],
                            capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and expected in result.stderr
    assert "Traceback" not in result.stderr
