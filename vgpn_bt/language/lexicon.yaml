# The closed-class words of the command language, shared by both parsing paths (the spaCy
# template path and the lark grammar). Object nouns and attributes are not here: they come from
# the world's Vocabulary (default: default_vocabulary.yaml).
#
# Every word has exactly one class; the class is the key the word gets in a shape string.

# Command verbs and the actions each may express. "go forward" is a move, "go to the door" a
# goto; "turn" never moves and "stop" never goes anywhere, so "turn forward" is rejected.
verbs:
  go: [goto, move]
  move: [goto, move]
  come: [goto]
  walk: [goto, move]
  drive: [goto, move]
  roll: [goto, move]
  run: [goto, move]
  proceed: [goto, move]
  travel: [goto, move]
  head: [goto]
  navigate: [goto]
  get: [goto]
  turn: [turn]
  rotate: [turn]
  spin: [turn]
  pivot: [turn]
  stop: [stop]
  halt: [stop]
  freeze: [stop]

# Determiners. Demonstratives are the pointing cue and become the instruction's demonstrative;
# articles are grammar only and never do.
demonstratives: [this, that]
articles: [the, a, an]

# Places: "go there", "come here" (demonstratives without an object).
places: [here, there]

# Directions: linear ones make a move, rotational ones a turn. Left and right reach the parser
# only as leftward / rightward (see rewrites): spaCy's trees for bare "left" are unstable.
linear_directions:
  forward: forward
  backward: backward
  back: backward
rotational_directions:
  leftward: left
  rightward: right
  around: around

# Function words that keep their own spelling as their key.
particles: [to, by, over]

# Units: written forms (already singular after normalisation) -> (instruction unit, scale).
units:
  degree: [degree, 1.0]
  meter: [meter, 1.0]
  centimeter: [meter, 0.01]
  foot: [meter, 0.3048]

# Singular forms of unit words; applied after the numbers have become digits.
unit_aliases:
  degrees: degree
  deg: degree
  meters: meter
  metre: meter
  metres: meter
  m: meter
  centimeters: centimeter
  centimetre: centimeter
  centimetres: centimeter
  cm: centimeter
  feet: foot
  ft: foot

# An amount with no unit: a turn can only be in degrees, so "turn left 90" is 90 degrees; a move
# has no such default ("move forward 2" is rejected: 2 what?).
default_units:
  turn: degree

# Contractions, expanded before anything else ("can't" -> "can not").
contractions:
  "can't": "can not"
  "won't": "will not"
  "don't": "do not"
  "doesn't": "does not"
  "let's": "let us"
  "i'd": "i would"
  "you'd": "you would"
  "i'm": "i am"
  "it's": "it is"
  "what's": "what is"
  "that's": "that is"
  "there's": "there is"
  "where's": "where is"
  "you're": "you are"
  "i'll": "i will"
  "you'll": "you will"

# Word-sequence rewrites, applied in order on whole words after numbers and units. They turn
# several wordings into one so that spaCy's trees stay few and stable. A row marked
# not-before-noun is skipped when an object, attribute or unknown word follows: "turn left" and
# "turn to the left by 90 degrees" are directions, "go to the left door" is not.
rewrites:
  - ["stop moving", "stop"]
  - ["stand still", "stop"]
  - ["stop there", "stop"]
  - ["stop here", "stop"]
  - ["hold on", "stop"]
  - ["back up", "move backward"]
  - ["u turn", "turn around"]
  - ["turn round", "turn around"]
  - ["straight ahead", "forward"]
  - ["straight forward", "forward"]
  - ["ahead", "forward"]
  - ["forwards", "forward"]
  - ["backwards", "backward"]
  - ["towards", "to"]
  - ["toward", "to"]
  - ["over to", "to"]
  - ["up to", "to"]
  - ["to the left", "leftward", not-before-noun]
  - ["to the right", "rightward", not-before-noun]
  - ["to your left", "leftward", not-before-noun]
  - ["to your right", "rightward", not-before-noun]
  - ["left", "leftward", not-before-noun]
  - ["right", "rightward", not-before-noun]

# Courtesy around a command, removed from either end until none is left.
polite_prefixes:
  - hey robot
  - ok robot
  - okay robot
  - robot
  - turtlebot
  - please
  - kindly
  - could you please
  - could you
  - can you please
  - can you
  - would you please
  - would you
  - will you
  - i want you to
  - i need you to
  - i would like you to
  - go ahead and
  - now
  - okay
  - ok
  - hey
  - and
  - then
  - just
trailing_courtesy:
  - please
  - for me
  - right now
  - now
  - robot
  - thanks
  - thank you

# Negations make a command mean its opposite: such a command is refused, never half-obeyed.
negations: [not, never, "no"]

# Other names for object categories, used only when the world knows the category but not the
# word ("couch" finds the world's "sofa"; a world with a "couch" keeps it).
synonyms:
  couch: sofa
  settee: sofa
  refrigerator: fridge
  tv: television
  telly: television
  doorway: door
  bookcase: bookshelf
  cupboard: cabinet
  bin: trash can
  dustbin: trash can
