# navground's antipodal swap with qpcoord as the agents' behaviour (after
# `pip install -e '.[bench]'`): navground_py run examples/navground/antipodal.yaml
# Change `behavior.type` to ORCA or HL to run navground's own behaviours on the same world.
steps: 600
time_step: 0.1
runs: 1
record_pose: true
record_collisions: true
record_task_events: true
terminate_when_all_idle_or_stuck: true
scenario:
  type: Antipodal
  radius: 3.0
  tolerance: 0.1
  groups:
    - type: agent
      number: 8
      radius: 0.3
      control_period: 0.1
      kinematics: {type: Omni, max_speed: 0.6}
      behavior: {type: qpcoord, optimal_speed: 0.6, update: qp}
      state_estimation: {type: Bounded, range: 5.0}
