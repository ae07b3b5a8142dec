# Pointing is needed (three chairs) and the person is in view, but both arms hang: the robot
# says "Sorry, where are you pointing at?" and does not move.
name: not_pointing
description: 'Not pointing - "Sorry, where are you pointing at?".'
world: ../worlds/scene2.yaml
robot:
  pose: [0.8, 3.2, 0.35]
person:
  position: [3.0, 4.3]
turns:
  - say: go to that chair
    expect:
      canonical: goto(chair, that)
      prompt: where_pointing
