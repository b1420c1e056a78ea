# qpcoord generate random --robots 4 --seed 0
name: random-n4-s0
description: 'generated: random, 4 robots, seed 0'
time: {dt: 0.1, limit: 61.6}
world:
  bounds: [-4.881378198842993, -4.881378198842993, 4.881378198842993, 4.881378198842993]
robots:
- name: r000
  model: xavier
  priority: 1
  start: [0.931, -1.565, 1.7102]
  goal: [0.297, 2.958, 1.7102]
- name: r001
  model: scout2
  priority: 2
  start: [-3.121, -3.288, -0.0178]
  goal: [2.148, -3.381, -0.0178]
- name: r002
  model: peoplebot
  priority: 3
  start: [2.13, 2.807, -1.4372]
  goal: [2.47, 0.282, -1.4372]
- name: r003
  model: bullwinkle
  priority: 4
  start: [0.725, 1.561, -2.3564]
  goal: [-1.362, -0.526, -2.3564]
