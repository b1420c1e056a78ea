# qpcoord generate corridor --robots 4 --seed 0
name: corridor-n4-s0
description: 'generated: corridor, 4 robots, seed 0'
time: {dt: 0.1, limit: 66.0}
world:
  bounds: [-4.5, -4.5, 4.5, 4.5]
  obstacles:
  - polygon:
    - [-2.5, 2.5]
    - [2.5, 2.5]
    - [2.5, 3.0]
    - [-2.5, 3.0]
  - polygon:
    - [-2.5, -3.0]
    - [2.5, -3.0]
    - [2.5, -2.5]
    - [-2.5, -2.5]
robots:
- name: r000
  model: xavier
  priority: 1
  start: [-3.0, -0.842, 0.0]
  goal: [3.0, -0.842, 0.0]
- name: r001
  model: scout2
  priority: 2
  start: [-3.0, 0.836, 0.0]
  goal: [3.0, 0.836, 0.0]
- name: r002
  model: peoplebot
  priority: 3
  start: [3.0, -0.85, 3.1416]
  goal: [-3.0, -0.85, 3.1416]
- name: r003
  model: bullwinkle
  priority: 4
  start: [3.0, 0.85, 3.1416]
  goal: [-3.0, 0.85, 3.1416]
