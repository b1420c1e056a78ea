# Paper Fig. 10: task-consistent motion. Bullwinkle (priority 2) drives 6 m straight ahead with
# its arm held out; a Nomad Super Scout (priority 1) stands parked next to its path. The base
# must detour around the Scout while the end effector moves straight over it: with `force` the
# end effector's elastic coefficient is 500 times the other control points' (the paper's
# setting); with `qp` its start-goal line is a hard constraint of every way-pose QP.
name: fig10-task-consistent
description: Bullwinkle's end effector moves straight while its base avoids a Scout
time: {dt: 0.1, limit: 60.0}
world:
  bounds: [-5.0, -3.0, 5.0, 3.0]
method:
  d_r: 0.8                          # the range the paper's figures are reproduced with
  repulsion: current                # the paper: repel from present poses
  deadlock_window: 0                # the paper: no deadlock resolution
  update: qp
  application: unified
  way_poses: 20
  # The force update is stiff with k_c,ee = 500 k_c: its step gain must stay below about
  # 1 / (k_c,ee |J_ee|^2), so the base detours only with many small steps. Each QP solves the
  # stiff part exactly, so one per sampling time is enough.
  iterations: {force: 100, qp: 1}
  modification: first
  alpha: 0.001
robots:
  - name: scout
    model: scout2
    priority: 1
    start: [0.0, 0.05, 1.5708]
    goal: [0.0, 0.05, 1.5708]
  - name: bullwinkle
    model: bullwinkle
    priority: 2
    start: {base: [-3.0, 0.0, 0.0], arm: [0.0, 0.9, -1.2, 0.3, 0.0]}
    goal: {base: [3.0, 0.0, 0.0], arm: [0.0, 0.9, -1.2, 0.3, 0.0]}
    # The unified application needs a base that can follow its chord (paper Fig. 11a): here
    # Bullwinkle's base moves holonomically. fig11_unified shows the skid-steer case.
    drive: holonomic
    elastic: {base: 1.0, ee: 500.0}
    task: {ee_line: true}
