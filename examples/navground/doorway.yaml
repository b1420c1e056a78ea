# Six two-wheeled agents through a 1.6 m doorway in a wall, three from each side, with
# qpcoord as their behaviour: navground_py run examples/navground/doorway.yaml
# Change `behavior.type` to ORCA or HL to run navground's own behaviours on the same world.
steps: 900
time_step: 0.1
runs: 1
record_pose: true
record_collisions: true
record_task_events: true
terminate_when_all_idle_or_stuck: true
scenario:
  walls:
    - line: [[0.0, -6.0], [0.0, -0.8]]
    - line: [[0.0, 0.8], [0.0, 6.0]]
  groups:
    - type: agent
      number: 3
      radius: 0.25
      control_period: 0.1
      position: {sampler: sequence, values: [[-4.0, -1.5], [-4.0, 0.0], [-4.0, 1.5]]}
      orientation: 0.0
      kinematics: {type: 2WDiff, max_speed: 0.8, wheel_axis: 0.4}
      behavior: {type: qpcoord, optimal_speed: 0.8}
      task:
        type: Waypoints
        loop: false
        tolerance: 0.15
        waypoints: {sampler: sequence, values: [[[4.0, 1.5]], [[4.0, 0.0]], [[4.0, -1.5]]]}
      state_estimation: {type: Bounded, range: 12.0}
    - type: agent
      number: 3
      radius: 0.25
      control_period: 0.1
      position: {sampler: sequence, values: [[4.0, -1.0], [4.0, 1.0], [4.0, 2.5]]}
      orientation: 3.1416
      kinematics: {type: 2WDiff, max_speed: 0.8, wheel_axis: 0.4}
      behavior: {type: qpcoord, optimal_speed: 0.8}
      task:
        type: Waypoints
        loop: false
        tolerance: 0.15
        waypoints: {sampler: sequence, values: [[[-4.0, -1.0]], [[-4.0, 1.0]], [[-4.0, 2.5]]]}
      state_estimation: {type: Bounded, range: 12.0}
