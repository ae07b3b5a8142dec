# A relative turn: no pointing, the base turns in place by 90 degrees.
name: turn_left
description: '"turn 90 degrees left" - a relative motion, no pointing.'
world: ../worlds/scene1.yaml
robot:
  pose: [1.5, 2.5, 0.0]
person:
  position: [3.5, 3.2]
turns:
  - say: turn 90 degrees left
    expect:
      canonical: turn(left, 90, degree)
