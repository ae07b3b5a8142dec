# Scene 2: three chairs and a bed. The person points at the red chair by the bed, 10 degrees
# off to their left and 5 degrees too high, so the floor point lands by the bed; VGPN takes the
# chair nearest the floor point, which is the one meant (pointing-only would stop at the bed).
name: scene2_chair
description: 'Scene 2: "go to that chair" with imprecise pointing - the right chair wins.'
world: ../worlds/scene2.yaml
robot:
  pose: [0.8, 3.2, 0.35]
person:
  position: [3.0, 4.3]
turns:
  - say: go to that chair
    point_at: chair_2
    pointing_error_deg: [10, 5]
    expect:
      object: chair_2
      canonical: goto(chair, that)
