"""Table-driven: sentences and their canonical strings, and sentences that must be refused."""

import pytest

# The paper's four examples (DESIGN.md §1), exactly.
PAPER_EXAMPLES = [
    ("go to that chair", "goto(chair, that)"),
    ("go there", "goto(there)"),
    ("go to that black chair", "goto(chair, black, that)"),
    ("turn 90 degree left", "turn(left, 90, degree)"),
]

UNDERSTOOD = [
    # goto an object: articles are not demonstratives, this/that are
    ("go to the red chair", "goto(chair, red)"),
    ("go to the door", "goto(door)"),
    ("move to that big table", "goto(table, big, that)"),
    ("go to this chair", "goto(chair, this)"),
    ("go to the chair", "goto(chair)"),
    ("go to a chair", "goto(chair)"),
    ("go to chair", "goto(chair)"),
    ("go to the big black chair", "goto(chair, big, black)"),
    ("go to that small round table", "goto(table, small, round, that)"),
    ("walk to that small round table", "goto(table, small, round, that)"),
    ("go to the white door", "goto(door, white)"),
    ("go to that red sofa", "goto(sofa, red, that)"),
    ("go to that fridge", "goto(fridge, that)"),
    ("navigate to the sofa", "goto(sofa)"),
    ("head to the desk", "goto(desk)"),
    ("get to the fridge", "goto(fridge)"),
    ("drive to the bed", "goto(bed)"),
    ("come to this chair", "goto(chair, this)"),
    ("move to the desk", "goto(desk)"),
    ("go towards that window", "goto(window, that)"),
    ("go over to the blue cabinet", "goto(cabinet, blue)"),
    ("go to that chair over there", "goto(chair, that)"),
    ("go to the door there", "goto(door, there)"),
    ("go to this door here", "goto(door, this)"),
    ("go to the coffee table", "goto(coffee table)"),
    ("go to that trash can", "goto(trash can, that)"),
    ("go to the couch", "goto(couch)"),
    ("go to the tall lamp", "goto(lamp, tall)"),
    ("go to that big wooden wardrobe", "goto(wardrobe, big, wooden, that)"),
    # goto here / there
    ("go over there", "goto(there)"),
    ("come here", "goto(here)"),
    ("come over here", "goto(here)"),
    ("head over there", "goto(there)"),
    ("move there", "goto(there)"),
    ("go right there", "goto(there)"),
    ("come right here", "goto(here)"),
    # turn
    ("turn left", "turn(left)"),
    ("turn right", "turn(right)"),
    ("turn to the left", "turn(left)"),
    ("turn to your right", "turn(right)"),
    ("turn 90 degrees left", "turn(left, 90, degree)"),
    ("turn ninety degrees left", "turn(left, 90, degree)"),
    ("turn right by 45 degrees", "turn(right, 45, degree)"),
    ("turn right by forty five degrees", "turn(right, 45, degree)"),
    ("turn right by forty-five degrees", "turn(right, 45, degree)"),
    ("turn left 90 degrees", "turn(left, 90, degree)"),
    ("turn 45 degrees to the right", "turn(right, 45, degree)"),
    ("turn by 90 degrees left", "turn(left, 90, degree)"),
    ("turn left by ninety degrees", "turn(left, 90, degree)"),
    ("turn ninety degrees to the left", "turn(left, 90, degree)"),
    ("turn right ninety degrees", "turn(right, 90, degree)"),
    ("rotate left 30 degrees", "turn(left, 30, degree)"),
    ("rotate one hundred and eighty degrees left", "turn(left, 180, degree)"),
    ("turn a hundred and twenty degrees right", "turn(right, 120, degree)"),
    ("turn left ninety", "turn(left, 90, degree)"),
    ("turn ninety left", "turn(left, 90, degree)"),
    ("turn 30° right", "turn(right, 30, degree)"),
    ("turn around", "turn(around)"),
    ("spin around", "turn(around)"),
    ("u turn", "turn(around)"),
    ("turn round", "turn(around)"),
    # move
    ("go forward", "move(forward)"),
    ("move forward", "move(forward)"),
    ("go backward", "move(backward)"),
    ("go backwards", "move(backward)"),
    ("go back", "move(backward)"),
    ("go straight ahead", "move(forward)"),
    ("go ahead", "move(forward)"),
    ("back up", "move(backward)"),
    ("move back 2 meters", "move(backward, 2, meter)"),
    ("go backward one meter", "move(backward, 1, meter)"),
    ("move forward two meters", "move(forward, 2, meter)"),
    ("go forward by 2 meters", "move(forward, 2, meter)"),
    ("move 2 meters forward", "move(forward, 2, meter)"),
    ("go three meters forward", "move(forward, 3, meter)"),
    ("move two metres backwards", "move(backward, 2, meter)"),
    ("back up one meter", "move(backward, 1, meter)"),
    ("move forward a meter", "move(forward, 1, meter)"),
    ("go forward half a meter", "move(forward, 0.5, meter)"),
    ("move forward 1.5 meters", "move(forward, 1.5, meter)"),
    ("move forward one and a half meters", "move(forward, 1.5, meter)"),
    ("go forward two point five meters", "move(forward, 2.5, meter)"),
    ("move forward 50 centimeters", "move(forward, 0.5, meter)"),
    ("walk forward 3 feet", "move(forward, 0.9144, meter)"),
    ("drive backward 2 m", "move(backward, 2, meter)"),
    # stop
    ("stop", "stop()"),
    ("halt", "stop()"),
    ("freeze", "stop()"),
    ("stop moving", "stop()"),
    ("stand still", "stop()"),
    ("stop right there", "stop()"),
    ("stop right now", "stop()"),
    # courtesy, wake words and typed punctuation around any of them
    ("please go to the door", "goto(door)"),
    ("go to the door please", "goto(door)"),
    ("can you turn left", "turn(left)"),
    ("could you please go over there?", "goto(there)"),
    ("Robot, stop!", "stop()"),
    ("robot please turn around", "turn(around)"),
    ("hey robot come here", "goto(here)"),
    ("Please, could you move back two meters?", "move(backward, 2, meter)"),
    ("can you go to that black chair please", "goto(chair, black, that)"),
    ("would you turn right by ninety degrees", "turn(right, 90, degree)"),
    ("I want you to go to the red chair", "goto(chair, red)"),
    ("I'd like you to go forward", "move(forward)"),
    ("okay robot, go there now", "goto(there)"),
    ("GO TO THAT BLACK CHAIR", "goto(chair, black, that)"),
    ("  go   to the   door  ", "goto(door)"),
    ("Gó to the dóor", "goto(door)"),
    ("go ahead and turn left", "turn(left)"),
    ("please stop", "stop()"),
]

REJECTED = [
    # out of domain, and what a grammar-forced recogniser makes of it
    ("what time is it", "no action word"),
    ("hello", "no action word"),
    ("the chair", "no action word"),
    ("go to this red", "incomplete"),
    ("go to the table on", "unexpected 'on'"),
    ("go to the chair near the door", "unexpected 'near'"),
    ("go to the door and turn left", "unexpected"),
    # unknown words named
    ("go to that giraffe", "giraffe"),
    ("go to the kitchen", "kitchen"),
    ("go to the shiny chair", "shiny"),
    # incomplete
    ("go", "needs a destination"),
    ("go to", "incomplete"),
    ("go to the", "incomplete"),
    ("go to that", "incomplete"),
    ("turn", "needs a destination"),
    ("move forward two", "2 what"),
    ("turn left by", "incomplete"),
    ("move forward meters", "unexpected 'meter'"),
    # verbs that cannot do the action
    ("turn forward", "'turn' cannot"),
    ("go left", "'go' cannot"),
    ("stop forward", "'stop' cannot"),
    ("turn to the door", "'turn' cannot"),
    ("come back", "'come' cannot"),
    # units, amounts, limits
    ("turn left 2 meters", "degrees"),
    ("move forward 90 degrees", "meters"),
    ("move forward 500 meters", "limit"),
    ("turn left 720 degrees", "limit"),
    ("move forward 0 meters", "positive"),
    ("turn around 180 degrees", "no amount"),
    ("turn 90 degrees", "ends too early"),
    # negation is never half-obeyed
    ("don't go to the door", "negated"),
    ("do not move", "negated"),
    ("never turn left", "negated"),
    # two of a kind
    ("go to the chair table", "chair"),
    ("move forward backward", "two words for one direction"),
    ("turn left right", "two words for one direction"),
    ("turn right there", "unexpected 'there'"),
    ("go to the café table", "unknown attribute 'cafe'"),
    # courtesy only
    ("please", "courtesy"),
    ("robot", "courtesy"),
]


@pytest.mark.parametrize(("text", "canonical"), PAPER_EXAMPLES)
def test_paper_examples(parser, text, canonical):
    result = parser.parse(text)
    assert result.ok, result.error
    assert result.canonical == canonical
    assert result.instruction.canonical == canonical


@pytest.mark.parametrize(("text", "canonical"), UNDERSTOOD)
def test_understood(parser, text, canonical):
    result = parser.parse(text)
    assert result.error is None
    assert result.ok
    assert result.canonical == canonical


@pytest.mark.parametrize(("text", "reason"), REJECTED)
def test_rejected_with_reason(parser, text, reason):
    result = parser.parse(text)
    assert not result.ok
    assert result.instruction is None and result.canonical is None
    assert reason in result.error


def test_tables_are_large_enough():
    assert len(PAPER_EXAMPLES) + len(UNDERSTOOD) >= 80
    assert len(REJECTED) >= 20
    assert len({text for text, _ in UNDERSTOOD + REJECTED}) == len(UNDERSTOOD) + len(REJECTED)
