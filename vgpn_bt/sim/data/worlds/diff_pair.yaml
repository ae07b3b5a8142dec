# The paper's DIFF condition: two objects of different categories 20 cm apart, 2 m from the
# person; the spoken category alone picks the target. Same footprints as same_pair.yaml.
name: diff_pair
description: A chair and a box 20 cm apart, 2 m in front of the person.
map: pair_map.yaml
objects:
  - id: chair_a
    category: chair
    attributes: [black]
    position: [2.7, 1.0]
    size: [0.4, 0.4, 0.9]
  - id: box_b
    category: box
    attributes: [brown]
    position: [3.3, 1.0]
    size: [0.4, 0.4, 0.9]
