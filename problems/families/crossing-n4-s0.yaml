# qpcoord generate crossing --robots 4 --seed 0
name: crossing-n4-s0
description: 'generated: crossing, 4 robots, seed 0'
time: {dt: 0.1, limit: 74.5}
world:
  bounds: [-5.223021328623613, -5.223021328623613, 5.223021328623613, 5.223021328623613]
robots:
- name: r000
  model: xavier
  priority: 1
  start: [-3.686, -0.85, 0.0]
  goal: [3.7, -0.85, 0.0]
- name: r001
  model: scout2
  priority: 2
  start: [-3.723, 0.85, 0.0]
  goal: [3.7, 0.85, 0.0]
- name: r002
  model: peoplebot
  priority: 3
  start: [-0.896, -3.7, 1.5646]
  goal: [-0.85, 3.7, 1.5646]
- name: r003
  model: bullwinkle
  priority: 4
  start: [0.802, -3.7, 1.5643]
  goal: [0.85, 3.7, 1.5643]
