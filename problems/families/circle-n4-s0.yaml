# qpcoord generate circle --robots 4 --seed 0
name: circle-n4-s0
description: 'generated: circle, 4 robots, seed 0'
time: {dt: 0.1, limit: 66.5}
world:
  bounds: [-4.541146613038974, -4.541146613038974, 4.541146613038974, 4.541146613038974]
robots:
- name: r000
  model: xavier
  priority: 1
  start: [3.031, 0.017, -3.1361]
  goal: [-3.031, -0.017, -3.1361]
- name: r001
  model: scout2
  priority: 2
  start: [0.028, 3.041, -1.58]
  goal: [-0.028, -3.041, -1.58]
- name: r002
  model: peoplebot
  priority: 3
  start: [-3.01, 0.055, -0.0184]
  goal: [3.01, -0.055, -0.0184]
- name: r003
  model: bullwinkle
  priority: 4
  start: [-0.058, -3.022, 1.5515]
  goal: [0.058, 3.022, 1.5515]
