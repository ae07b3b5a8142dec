# The paper's DIFF condition: a chair and a box 20 cm apart, 2 m from the person. The chair is
# unique, so VGPN needs no pointing even though the person points between the two.
name: diff_pair
description: 'DIFF: a chair and a box 20 cm apart at 2 m - the word decides.'
world: ../worlds/diff_pair.yaml
robot:
  pose: [1.0, 2.5, 0.0]
person:
  position: [3.0, 3.0]
turns:
  - say: go to that chair
    point_at: [3.0, 1.0]
    expect:
      object: chair_a
      canonical: goto(chair, that)
