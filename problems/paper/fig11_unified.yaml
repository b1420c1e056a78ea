# Paper Fig. 11b: the method applied to the whole mobile manipulator with a nonholonomic base.
# Bullwinkle (skid-steer, priority 2) drives 6 m and moves its arm while a parked Scout
# (priority 1) stands near its path. The whole-body chord bends the base's path sideways while
# its yaw stays on the heading the arm prefers; the skid-steered base cannot move sideways, so
# its tracker falls behind the plan and the arm, carried by the base, leaves its plan.
# fig11_parts.yaml: the same robots, starts and goals planned in parts.
name: fig11-unified
description: whole-body chord on a skid-steered base; the base cannot follow it
time: {dt: 0.1, limit: 60.0}
world:
  bounds: [-5.0, -3.0, 5.0, 3.0]
method:
  d_r: 0.8                          # the range the paper's figures are reproduced with
  repulsion: current                # the paper: repel from present poses
  deadlock_window: 0                # the paper: no deadlock resolution
  update: force
  application: unified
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
