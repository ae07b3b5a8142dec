# The paper's Scene 1: a room with one door (so "go to that door" needs no pointing) and other
# furniture. Room 7 m x 5 m; the door is in the far (x = 7) wall.
name: scene1
description: A living room with a unique door, a table, a chair, a sofa and a shelf.
map: scene1_map.yaml
objects:
  - id: door_1
    category: door
    attributes: [brown, wooden]
    position: [6.95, 2.5]
    size: [0.10, 0.90, 2.0]
  - id: table_1
    category: table
    attributes: [brown, wooden]
    position: [4.6, 0.9]
    size: [1.2, 0.8, 0.75]
  - id: chair_1
    category: chair
    attributes: [black]
    position: [4.6, 1.75]
    size: [0.45, 0.45, 0.9]
  - id: sofa_1
    category: sofa
    attributes: [blue]
    position: [2.4, 4.45]
    size: [1.8, 0.8, 0.8]
  - id: shelf_1
    category: shelf
    attributes: [white]
    position: [6.6, 4.4]
    size: [0.5, 1.0, 1.8]
