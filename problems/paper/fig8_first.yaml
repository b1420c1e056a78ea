# Paper Fig. 8: the Nomad Super Scout (priority 1) starts on the PeopleBot's straight path, facing it,
# and moves away from it; the PeopleBot (priority 2) avoids it. Way-pose bookkeeping: first
# modification (paper Sect. 3.2).
name: fig8-first
description: Scout (priority 1) moves away from PeopleBot's path; modification first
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
  - name: scout
    model: scout2
    priority: 1
    start: [1.0, -0.3, 3.1416]
    goal: [-1.0, 3.5, 1.5708]
  - name: peoplebot
    model: peoplebot
    priority: 2
    start: [-3.5, 0.0, 0.0]
    goal: [3.5, 0.0, 0.0]
