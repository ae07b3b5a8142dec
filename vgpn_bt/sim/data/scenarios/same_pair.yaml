# The paper's SAME condition: two chairs 20 cm apart, 2 m from the person, who points at the
# right-hand one; only pointing tells them apart.
name: same_pair
description: 'SAME: two chairs 20 cm apart at 2 m - pointing decides.'
world: ../worlds/same_pair.yaml
robot:
  pose: [1.0, 2.5, 0.0]
person:
  position: [3.0, 3.0]
turns:
  - say: go to that chair
    point_at: chair_b
    expect:
      object: chair_b
      canonical: goto(chair, that)
