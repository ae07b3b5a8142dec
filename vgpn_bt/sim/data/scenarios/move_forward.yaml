# A relative move: no pointing, the base drives 1 m straight ahead (the way is clear).
name: move_forward
description: '"go forward 1 meter" - a relative motion, no pointing.'
world: ../worlds/scene1.yaml
robot:
  pose: [1.0, 2.5, 0.0]
person:
  position: [3.5, 3.4]
turns:
  - say: go forward 1 meter
    expect:
      canonical: move(forward, 1, meter)
