# Paper Fig. 11: the method applied in parts (the paper's remedy for a nonholonomic base). The
# same robots, starts and goals as fig11_unified.yaml: Bullwinkle's base is planned as a base
# (its planar chord, made feasible for the skid-steer base by the CasADi planner and executed
# by the tracker), and its arm by a chord in joint space on the executed base.
name: fig11-parts
description: base planned by the CasADi planner, arm chord on the executed base
time: {dt: 0.1, limit: 60.0}
world:
  bounds: [-5.0, -3.0, 5.0, 3.0]
method:
  d_r: 0.8                          # the range the paper's figures are reproduced with
  repulsion: current                # the paper: repel from present poses
  deadlock_window: 0                # the paper: no deadlock resolution
  update: force
  application: parts
  way_poses: 20
robots:
  - name: scout
    model: scout2
    priority: 1
    start: [0.0, 0.3, 1.5708]
    goal: [0.0, 0.3, 1.5708]
  - name: bullwinkle
    model: bullwinkle
    priority: 2
    start: {base: [-3.0, 0.0, 0.0], arm: [0.0, 0.9, -1.2, 0.3, 0.0]}
    goal: {base: [3.0, 0.0, 0.0], arm: [1.2, 0.4, -0.6, 0.2, 0.0]}
