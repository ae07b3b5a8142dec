"""The template table: every row's example parses to its shape; a new form is a new row."""

import textwrap

import pytest

from vgpn_bt.language.parser import CommandParser
from vgpn_bt.language.templates import (
    TEMPLATES_PATH,
    TemplateError,
    TemplateTable,
    parse_template,
)

SHIPPED = TemplateTable.load()


@pytest.mark.parametrize("template", SHIPPED.templates, ids=lambda t: t.name)
def test_every_row_example_parses_to_its_shape(parser, template):
    assert template.example and template.canonical, "every row documents an example"
    result = parser.parse(template.example)
    assert result.shape == template.shape
    assert result.template == template.name
    assert result.canonical == template.canonical


def test_markers_are_removed_in_the_shape():
    (root,) = parse_template("V=verb__ROOT(to__prep(obj=object__pobj(det=determiner__det)))")
    assert root.shape == "V__ROOT(to__prep(obj__pobj(det__det)))"
    assert root.slot == "verb"
    assert root.children[0].children[0].slot == "object"
    (leaf,) = parse_template("___advmod")
    assert (leaf.key, leaf.dep, leaf.slot) == ("_", "advmod", None)


def test_any_number_of_attributes_shares_one_shape(parser):
    one = parser.parse("go to the black chair")
    three = parser.parse("go to the big old black chair")
    assert one.shape == three.shape
    assert three.canonical == "goto(chair, big, old, black)"


def test_a_new_sentence_form_is_one_new_row(tmp_path):
    sentence = "move forward for two meters"
    assert not CommandParser().parse(sentence).ok
    new_row = (
        "  - name: move-direction-for-distance\n"
        "    action: move\n"
        "    template: "
        "V=verb__ROOT(lin=direction__advmod,IN__prep(unit=unit__pobj(num=amount__nummod)))\n"
        "    example: move forward for two meters\n"
    )
    table = tmp_path / "templates.yaml"
    table.write_text(TEMPLATES_PATH.read_text(encoding="utf-8") + new_row, encoding="utf-8")
    result = CommandParser(templates=table).parse(sentence)
    assert result.ok, result.error
    assert result.canonical == "move(forward, 2, meter)"
    assert result.template == "move-direction-for-distance"
    assert result.source == "template"
    other = CommandParser(templates=table).parse("go backward for 1 meter")
    assert other.canonical == "move(backward, 1, meter)"


def test_a_wrong_row_is_caught_by_the_grammar(tmp_path):
    # This row forgets the attribute marker: the grammar still reads "black", so the two
    # readings disagree and the command is refused rather than half understood.
    table = tmp_path / "templates.yaml"
    table.write_text(
        textwrap.dedent(
            """\
            templates:
              - name: forgets-attributes
                action: goto
                template: V=verb__ROOT(to__prep(obj=object__pobj(det=determiner__det,attr__amod)))
            """
        ),
        encoding="utf-8",
    )
    result = CommandParser(templates=table).parse("go to that black chair")
    assert not result.ok
    assert "two readings" in result.error
    assert "goto(chair, that)" in result.error and "goto(chair, black, that)" in result.error


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("templates: nope", "top-level 'templates:' list"),
        ("[1, 2", "cannot read templates"),
        ("templates:\n  - name: x\n    action: fly\n    template: V__ROOT\n", "action 'fly'"),
        ("templates:\n  - name: x\n    action: stop\n", "field 'template'"),
        ("templates:\n  - name: x\n    action: stop\n    template: V=colour__ROOT\n", "slot"),
        ("templates:\n  - name: x\n    action: stop\n    template: V__ROOT(det__det\n", "')'"),
        (
            "templates:\n  - {name: a, action: stop, template: V__ROOT}\n"
            "  - {name: b, action: stop, template: V=verb__ROOT}\n",
            "one shape",
        ),
        (
            "templates:\n  - {name: a, action: stop, template: V__ROOT}\n"
            "  - {name: a, action: stop, template: V__ROOT(det__det)}\n",
            "two rows named",
        ),
    ],
)
def test_bad_template_files_name_the_file_and_row(tmp_path, content, message):
    path = tmp_path / "bad.yaml"
    path.write_text(content, encoding="utf-8")
    with pytest.raises(TemplateError) as error:
        TemplateTable.load(path)
    assert str(path) in str(error.value)
    assert message in str(error.value)


def test_missing_template_file_is_an_error(tmp_path):
    with pytest.raises(TemplateError, match="missing.yaml"):
        TemplateTable.load(tmp_path / "missing.yaml")
