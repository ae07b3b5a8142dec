# An object the robot knows the word for but this room does not have: the robot says so and
# does not move. The person points (at the floor) so that the flow gets as far as choosing a
# target. (A word outside every vocabulary, "giraffe", cannot be heard at all by the
# grammar-constrained recogniser: that case is the out-of-grammar scenario's.)
name: unknown_object
description: '"go to that bed" - no bed in this room.'
world: ../worlds/scene1.yaml
robot:
  pose: [1.0, 2.5, 0.0]
person:
  position: [3.5, 3.2]
turns:
  - say: go to that bed
    point_at: [3.0, 1.5]
    expect:
      prompt: no_such_object
