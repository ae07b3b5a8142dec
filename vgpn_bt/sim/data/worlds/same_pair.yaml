# The paper's SAME condition: two objects of the same category 20 cm apart (edge to edge), 2 m
# from the person; only pointing can tell them apart. Shares its map with diff_pair.yaml.
name: same_pair
description: Two chairs 20 cm apart, 2 m in front of the person.
map: pair_map.yaml
objects:
  - id: chair_a
    category: chair
    attributes: [black]
    position: [2.7, 1.0]
    size: [0.4, 0.4, 0.9]
  - id: chair_b
    category: chair
    attributes: [red]
    position: [3.3, 1.0]
    size: [0.4, 0.4, 0.9]
