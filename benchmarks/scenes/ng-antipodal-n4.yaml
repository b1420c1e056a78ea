name: ng-antipodal-n4
description: written by benchmarks/vs_peers.py from navground's scenario of that name
time:
  dt: 0.1
  limit: 76.0
world:
  bounds:
  - -6.0
  - -6.0
  - 6.0
  - 6.0
robots:
- name: a00
  model: xavier
  priority: auto
  start:
  - 4.0
  - 0.0
  - 3.1416
  goal:
  - -4.0
  - -0.0
  - 3.1416
- name: a01
  model: xavier
  priority: auto
  start:
  - -0.0
  - 4.0
  - 4.7124
  goal:
  - 0.0
  - -4.0
  - 4.7124
- name: a02
  model: xavier
  priority: auto
  start:
  - -4.0
  - -0.0
  - 6.2832
  goal:
  - 4.0
  - 0.0
  - 6.2832
- name: a03
  model: xavier
  priority: auto
  start:
  - 0.0
  - -4.0
  - 7.854
  goal:
  - -0.0
  - 4.0
  - 7.854
