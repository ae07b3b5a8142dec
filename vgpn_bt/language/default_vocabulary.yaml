# The vocabulary the parser uses when no world is given: common household objects (singular)
# and the attributes people use to tell them apart. A semantic map replaces it with the
# categories and attributes of its own objects.
categories:
  - armchair
  - bed
  - bench
  - bookshelf
  - box
  - cabinet
  - chair
  - couch
  - counter
  - cupboard
  - desk
  - door
  - dresser
  - fridge
  - lamp
  - microwave
  - oven
  - plant
  - printer
  - shelf
  - sink
  - sofa
  - stool
  - table
  - television
  - toilet
  - trash can
  - wardrobe
  - window
  - coffee table
attributes:
  # colours
  - black
  - white
  - grey
  - gray
  - red
  - green
  - blue
  - yellow
  - orange
  - brown
  - pink
  - purple
  # sizes and shapes
  - big
  - small
  - large
  - little
  - tall
  - short
  - long
  - round
  - square
  # materials and age
  - wooden
  - metal
  - plastic
  - glass
  - old
  - new
