# Speech that is not a command: the robot says it did not understand and does not move.
name: out_of_grammar
description: '"what time is it" - not a command.'
world: ../worlds/scene1.yaml
robot:
  pose: [1.0, 2.5, 0.0]
person:
  position: [3.5, 3.2]
turns:
  - say: what time is it
    expect:
      prompt: not_understood
