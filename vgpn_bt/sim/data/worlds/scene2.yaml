# The paper's Scene 2: three chairs and a bed. "go to that chair" needs pointing (three
# chairs); the person points imprecisely at the chair next to the bed, so the floor point lands
# by the bed while the nearest chair is still the one meant. Room 6 m x 6 m.
name: scene2
description: A bedroom with three chairs and a bed.
map: scene2_map.yaml
objects:
  - id: bed_1
    category: bed
    attributes: [white]
    position: [4.9, 1.1]
    size: [2.0, 1.6, 0.55]
  - id: chair_1
    category: chair
    attributes: [black]
    position: [1.8, 0.8]
    size: [0.45, 0.45, 0.9]
  - id: chair_2
    category: chair
    attributes: [red]
    position: [3.4, 2.3]
    size: [0.45, 0.45, 0.9]
  - id: chair_3
    category: chair
    attributes: [green]
    position: [4.6, 5.0]
    size: [0.45, 0.45, 0.9]
