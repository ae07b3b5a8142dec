# "go there": no object named, so the target is the floor point itself.
name: go_there
description: '"go there" - the pointed floor point is the target.'
world: ../worlds/scene1.yaml
robot:
  pose: [1.0, 2.5, 0.0]
person:
  position: [3.5, 3.2]
turns:
  - say: go there
    point_at: [2.6, 1.4]
    expect:
      point: [2.6, 1.4]
      canonical: goto(there)
