# Scene 1: the room has one door, so "go to that door" needs no pointing (the person stands
# with both arms down) and the robot goes straight to the door.
name: scene1_door
description: 'Scene 1: "go to that door" with a unique door - no pointing needed.'
world: ../worlds/scene1.yaml
robot:
  pose: [1.0, 2.5, 0.0]
person:
  position: [3.5, 3.2]
turns:
  - say: go to that door
    expect:
      object: door_1
      canonical: goto(door, that)
