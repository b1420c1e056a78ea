# Paper Fig. 5: Bullwinkle, Nomad Super Scout II and PeopleBot cross with no priority:
# all three share priority 1, so each avoids the other two.
name: fig5-no-priority
description: Bullwinkle, Scout and PeopleBot cross; no priority (all avoid all)
time: {dt: 0.1, limit: 60.0}
world:
  bounds: [-5.0, -5.0, 5.0, 5.0]
method:
  d_r: 0.8                          # the range the paper's figures are reproduced with
  repulsion: current                # the paper: repel from present poses
  deadlock_window: 0                # the paper: no deadlock resolution
  # The paper's robots follow their chords: the tracker executes the chord as the look-ahead
  # law drives it (the default, casadi, plans the bases instead).
  base_planner: chord
  update: force
  way_poses: 20
  iterations: 3
  modification: first
robots:
  - name: bullwinkle
    model: bullwinkle
    priority: 1
    start: [-3.5, 0.0, 0.0]
    goal: [3.5, 0.0, 0.0]
  - name: scout
    model: scout2
    priority: 1
    start: [-3.1, -2.5, 0.7]
    goal: [3.2, 2.9, 0.7]
  - name: peoplebot
    model: peoplebot
    priority: 1
    start: [-0.5, -4.2, 1.4]
    goal: [0.9, 3.7, 1.4]
