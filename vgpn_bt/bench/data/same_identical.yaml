# fig6's SAME layout: two objects of the same category AND the same attributes, 20 cm apart
# (edge to edge), 2 m from the user: nothing said can tell them apart, only pointing. (The
# simulator's same_pair.yaml gives the two chairs different colours.) Same footprints and map as
# the simulator's diff_pair.yaml.
name: same_identical
description: Two identical black chairs 20 cm apart, 2 m in front of the user.
map: ../../sim/data/worlds/pair_map.yaml
objects:
  - id: chair_a
    category: chair
    attributes: [black]
    position: [2.7, 1.0]
    size: [0.4, 0.4, 0.9]
  - id: chair_b
    category: chair
    attributes: [black]
    position: [3.3, 1.0]
    size: [0.4, 0.4, 0.9]
