"""Navigation on a pre-built map: costmap, planners, controller, goal lifecycle, safety."""
