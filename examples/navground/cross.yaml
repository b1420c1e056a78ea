# navground's cross: four streams through a square, each agent shuttling between two targets
# (looping tasks: judged by collisions and throughput), with qpcoord as the behaviour:
# navground_py run examples/navground/cross.yaml
# Change `behavior.type` to ORCA or HL to run navground's own behaviours on the same world.
steps: 600
time_step: 0.1
runs: 1
record_pose: true
record_collisions: true
record_task_events: true
scenario:
  type: Cross
  side: 8.0
  tolerance: 0.25
  agent_margin: 0.3
  add_safety_to_agent_margin: false
  groups:
    - type: agent
      number: 8
      radius: 0.3
      control_period: 0.1
      kinematics: {type: Omni, max_speed: 0.6}
      behavior: {type: qpcoord, optimal_speed: 0.6}
      state_estimation: {type: Bounded, range: 5.0}
