# Pointing is needed (three chairs) but the person stands behind the robot, out of the
# camera's view: the robot says "Sorry, I can't see you!" and does not move.
name: nobody_in_view
description: 'Nobody in view - "Sorry, I can''t see you!".'
world: ../worlds/scene2.yaml
robot:
  pose: [2.5, 3.2, 0.0]
person:
  position: [1.0, 3.2]
turns:
  - say: go to that chair
    point_at: chair_1
    expect:
      canonical: goto(chair, that)
      prompt: cant_see_you
