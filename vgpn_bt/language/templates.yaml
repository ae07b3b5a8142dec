# The template table: each row maps one shape string (spaCy's tree of a normalised command, see
# vgpn_bt/language/shape.py) to an instruction. Markers KEY=SLOT__DEP say which node fills which
# slot: verb, object, attributes, determiner, place, direction, amount, unit. Keys: V command verb,
# det this/that/the/a, place here/there, lin forward/backward, rot leftward/rightward/around,
# num a number, unit degree/meter..., obj an object the world knows, attr an attribute it knows,
# to/by/over themselves. A new sentence form is a new row; `example` must parse to the row's shape
# and give `canonical` (the tests check every row).
templates:
  # --- goto an object -----------------------------------------------------------------------
  - name: goto-object
    action: goto
    template: V=verb__ROOT(to__prep(obj=object__pobj(det=determiner__det)))
    example: go to that chair
    canonical: goto(chair, that)
  - name: goto-object-bare
    action: goto
    template: V=verb__ROOT(to__prep(obj=object__pobj))
    example: go to chair
    canonical: goto(chair)
  - name: goto-object-attributes
    action: goto
    template: V=verb__ROOT(to__prep(obj=object__pobj(det=determiner__det,attr=attributes__amod)))
    example: go to that black chair
    canonical: goto(chair, black, that)
  - name: goto-object-attributes-compound
    action: goto
    template: >-
      V=verb__ROOT(to__prep(obj=object__pobj(det=determiner__det,attr=attributes__amod,attr=attributes__compound)))
    example: walk to that small round table
    canonical: goto(table, small, round, that)
  - name: goto-object-place
    action: goto
    template: V=verb__ROOT(to__prep(obj=object__pobj(det=determiner__det)),place=place__advmod)
    example: go to the door there
    canonical: goto(door, there)
  - name: goto-object-over-place
    action: goto
    template: >-
      V=verb__ROOT(to__prep(obj=object__pobj(det=determiner__det)),place=place__advmod(over__advmod))
    example: go to that chair over there
    canonical: goto(chair, that)
  # --- goto here / there --------------------------------------------------------------------
  - name: goto-place
    action: goto
    template: V=verb__ROOT(place=place__advmod)
    example: go there
    canonical: goto(there)
  - name: goto-over-place
    action: goto
    template: V=verb__ROOT(place=place__advmod(over__advmod))
    example: go over there
    canonical: goto(there)
  - name: goto-over-place-particle
    action: goto
    template: V=verb__ROOT(over__prt,place=place__advmod)
    example: come over here
    canonical: goto(here)
  # --- move ---------------------------------------------------------------------------------
  - name: move-direction
    action: move
    template: V=verb__ROOT(lin=direction__advmod)
    example: go forward
    canonical: move(forward)
  - name: move-direction-distance
    action: move
    template: V=verb__ROOT(lin=direction__advmod,unit=unit__npadvmod(num=amount__nummod))
    example: move back 2 meters
    canonical: move(backward, 2, meter)
  - name: move-distance-direction
    action: move
    template: V=verb__ROOT(lin=direction__advmod(unit=unit__npadvmod(num=amount__nummod)))
    example: move two meters forward
    canonical: move(forward, 2, meter)
  - name: move-direction-by-distance
    action: move
    template: V=verb__ROOT(lin=direction__advmod,by__prep(unit=unit__pobj(num=amount__nummod)))
    example: go forward by 2 meters
    canonical: move(forward, 2, meter)
  # --- turn ---------------------------------------------------------------------------------
  - name: turn-direction
    action: turn
    template: V=verb__ROOT(rot=direction__advmod)
    example: turn right
    canonical: turn(right)
  - name: turn-direction-complement
    action: turn
    template: V=verb__ROOT(rot=direction__acomp)
    example: turn left
    canonical: turn(left)
  - name: turn-direction-particle
    action: turn
    template: V=verb__ROOT(rot=direction__prt)
    example: spin around
    canonical: turn(around)
  - name: turn-angle-direction
    action: turn
    template: V=verb__ROOT(rot=direction__dobj(unit=unit__compound(num=amount__nummod)))
    example: turn 90 degree left
    canonical: turn(left, 90, degree)
  - name: turn-angle-direction-advmod
    action: turn
    template: V=verb__ROOT(rot=direction__advmod(unit=unit__compound(num=amount__nummod)))
    example: turn 45 degrees to the right
    canonical: turn(right, 45, degree)
  - name: turn-direction-angle
    action: turn
    template: V=verb__ROOT(rot=direction__advmod,unit=unit__npadvmod(num=amount__nummod))
    example: turn left 90 degrees
    canonical: turn(left, 90, degree)
  - name: turn-direction-object-angle
    action: turn
    template: V=verb__ROOT(rot=direction__dobj,unit=unit__npadvmod(num=amount__nummod))
    example: rotate left 30 degrees
    canonical: turn(left, 30, degree)
  - name: turn-direction-by-angle
    action: turn
    template: V=verb__ROOT(rot=direction__advmod,by__prep(unit=unit__pobj(num=amount__nummod)))
    example: turn right by 45 degrees
    canonical: turn(right, 45, degree)
  - name: turn-by-angle-direction
    action: turn
    template: V=verb__ROOT(by__prep(rot=direction__pobj(unit=unit__compound(num=amount__nummod))))
    example: turn by 90 degrees left
    canonical: turn(left, 90, degree)
  - name: turn-number-direction
    action: turn
    template: V=verb__ROOT(rot=direction__dobj(num=amount__nummod))
    example: turn ninety left
    canonical: turn(left, 90, degree)
  # --- stop ---------------------------------------------------------------------------------
  - name: stop
    action: stop
    template: V=verb__ROOT
    example: stop
    canonical: stop()
