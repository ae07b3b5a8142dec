"""The tree-file loader: builds the shipped trees, rejects bad files naming file, line and tag."""

from pathlib import Path

import py_trees
import pytest

from vgpn_bt.behaviours.loader import TreeFileError, load_tree
from vgpn_bt.behaviours.model import model_is_current, with_model
from vgpn_bt.behaviours.nodes import build_registry

TREES = Path(__file__).resolve().parents[3] / "trees"


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def load_text(tmp_path, text, name="tree.xml"):
    path = tmp_path / name
    path.write_text(text)
    return load_tree(path, build_registry())


@pytest.mark.parametrize("name", ["vgpn.xml", "pointing_only.xml"])
def test_shipped_trees_build_with_every_node_named(name):
    loaded = load_tree(TREES / name, build_registry())
    names = [node.name for node in loaded.root.iterate()]
    assert len(names) == len(set(names))
    assert all(names)
    assert loaded.root.name == "root"
    assert loaded.tags["safety/guard"] == "ReactiveSequence"


@pytest.mark.parametrize("name", ["vgpn.xml", "pointing_only.xml", "subtrees.xml"])
def test_shipped_trees_carry_the_current_tree_nodes_model(name):
    assert model_is_current(TREES / name, build_registry())


def test_unknown_node_names_file_line_and_tag(tmp_path):
    text = """<root>
  <BehaviorTree ID="Main">
    <Sequence name="s">
      <Fly name="fly"/>
    </Sequence>
  </BehaviorTree>
</root>"""
    with pytest.raises(TreeFileError) as raised:
        load_text(tmp_path, text)
    assert raised.value.line == 4
    assert raised.value.tag == "Fly"
    assert str(raised.value).startswith(f"{tmp_path / 'tree.xml'}:4: <Fly>")
    assert "not a known node" in str(raised.value)


def test_unnamed_node_is_rejected(tmp_path):
    text = '<root>\n<BehaviorTree ID="Main">\n<Sequence name="s">\n<Stop/>\n</Sequence>\n' \
           '</BehaviorTree>\n</root>'
    with pytest.raises(TreeFileError, match=r"tree.xml:4: <Stop> has no name attribute"):
        load_text(tmp_path, text)


def test_duplicate_names_are_rejected(tmp_path):
    text = """<root><BehaviorTree ID="M"><Sequence name="s">
<Stop name="a"/>
<Stop name="a"/>
</Sequence></BehaviorTree></root>"""
    with pytest.raises(TreeFileError, match=r":3: <Stop> name 'a' is already used at .*:2"):
        load_text(tmp_path, text)


def test_bad_parameter_value_and_unknown_attribute(tmp_path):
    bad_value = '<root><BehaviorTree ID="M"><MoveBy name="m" distance="far"/></BehaviorTree></root>'
    with pytest.raises(TreeFileError, match=r"<MoveBy> parameter 'distance': 'far' is not a float"):
        load_text(tmp_path, bad_value)
    unknown = '<root><BehaviorTree ID="M"><Stop name="s" speed="1"/></BehaviorTree></root>'
    with pytest.raises(TreeFileError, match=r"<Stop> has no port or parameter 'speed'"):
        load_text(tmp_path, unknown)
    missing = '<root><BehaviorTree ID="M"><Say name="s"/></BehaviorTree></root>'
    with pytest.raises(TreeFileError, match=r"<Say> needs the parameter 'prompt'"):
        load_text(tmp_path, missing)
    choice = '<root><BehaviorTree ID="M"><IsAction name="a" action="fly"/></BehaviorTree></root>'
    with pytest.raises(TreeFileError, match=r"'fly' is not one of goto, turn, move, stop"):
        load_text(tmp_path, choice)


def test_ports_take_keys_and_are_remapped(tmp_path):
    not_a_key = '<root><BehaviorTree ID="M"><Navigate name="n" goal="here"/></BehaviorTree></root>'
    with pytest.raises(TreeFileError, match=r"port 'goal' takes a blackboard key"):
        load_text(tmp_path, not_a_key)
    remapped = '<root><BehaviorTree ID="M"><Navigate name="n" goal="{/my/goal}"/></BehaviorTree>' \
               '</root>'
    loaded = load_text(tmp_path, remapped)
    assert loaded.root.keys["goal"] == "/my/goal"


def test_subtree_substitution_prefixes_and_errors(tmp_path):
    text = """<root main_tree_to_execute="M">
  <BehaviorTree ID="M">
    <Sequence name="s">
      <SubTree ID="Ask" name="first" prompt="listening"/>
      <SubTree ID="Ask" name="second" prompt="arrived"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Ask">
    <Say name="say" prompt="{prompt}"/>
  </BehaviorTree>
</root>"""
    loaded = load_text(tmp_path, text)
    assert loaded.node("first/say").prompt == "listening"
    assert loaded.node("second/say").prompt == "arrived"
    unresolved = text.replace(' prompt="arrived"', "")
    with pytest.raises(TreeFileError, match=r":9: <Say> parameter 'prompt' takes a constant"):
        load_text(tmp_path, unresolved)
    missing = text.replace('ID="Ask" name="second"', 'ID="Nope" name="second"')
    with pytest.raises(TreeFileError, match=r":5: <SubTree> ID 'Nope' names no <BehaviorTree>"):
        load_text(tmp_path, missing)
    recursive = text.replace('<Say name="say" prompt="{prompt}"/>',
                             '<SubTree ID="Ask" name="again"/>')
    with pytest.raises(TreeFileError, match="inside itself"):
        load_text(tmp_path, recursive)


def test_includes_and_their_errors(tmp_path):
    (tmp_path / "lib.xml").write_text(
        '<root><BehaviorTree ID="Halt"><Stop name="halt"/></BehaviorTree></root>'
    )
    text = """<root main_tree_to_execute="M"><include path="lib.xml"/>
<BehaviorTree ID="M"><SubTree ID="Halt" name="h"/></BehaviorTree></root>"""
    assert load_text(tmp_path, text).root.name == "h/halt"
    with pytest.raises(TreeFileError, match=r":1: <include> includes 'gone.xml'"):
        load_text(tmp_path, text.replace("lib.xml", "gone.xml"))


def test_malformed_xml_and_structure(tmp_path):
    with pytest.raises(TreeFileError, match=r"tree.xml:3: not well-formed XML: mismatched tag"):
        load_text(tmp_path, "<root>\n<BehaviorTree ID='M'>\n</root>")
    with pytest.raises(TreeFileError, match=r"<Sequence> Control nodes need a child"):
        load_text(tmp_path, '<root><BehaviorTree ID="M"><Sequence name="s"/></BehaviorTree></root>')
    with pytest.raises(TreeFileError, match=r"<Inverter> Decorator nodes take at most 1 child"):
        load_text(tmp_path, '<root><BehaviorTree ID="M"><Inverter name="i"><Stop name="a"/>'
                            '<Stop name="b"/></Inverter></BehaviorTree></root>')
    with pytest.raises(TreeFileError, match="cannot be read"):
        load_tree(tmp_path / "absent.xml", build_registry())


def test_builtin_controls_map_to_py_trees_memory_semantics(tmp_path):
    text = """<root><BehaviorTree ID="M"><ReactiveFallback name="f">
  <Sequence name="s"><AlwaysFailure name="x"/></Sequence>
  <ReactiveSequence name="r"><AlwaysSuccess name="y"/></ReactiveSequence>
</ReactiveFallback></BehaviorTree></root>"""
    loaded = load_text(tmp_path, text)
    assert loaded.root.memory is False
    assert loaded.node("s").memory is True
    assert loaded.node("r").memory is False
    loaded.root.tick_once()
    assert loaded.root.status == py_trees.common.Status.SUCCESS


def test_model_block_is_inserted_then_replaced():
    registry = build_registry()
    text = '<root><BehaviorTree ID="M"><Stop name="s"/></BehaviorTree>\n</root>\n'
    once = with_model(text, registry)
    assert '<Action ID="Say">' in once
    assert '<input_port name="prompt" type="std::string">' in once
    assert 'ID="Sequence"' not in once  # Groot2 knows the standard controls
    assert with_model(once, registry) == once
