name: ng-antipodal-n8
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
  start:
  - 2.8284
  - 2.8284
  - 3.927
  goal:
  - -2.8284
  - -2.8284
  - 3.927
- name: a02
  model: xavier
  start:
  - -0.0
  - 4.0
  - 4.7124
  goal:
  - 0.0
  - -4.0
  - 4.7124
- name: a03
  model: xavier
  start:
  - -2.8284
  - 2.8284
  - 5.4978
  goal:
  - 2.8284
  - -2.8284
  - 5.4978
- name: a04
  model: xavier
  start:
  - -4.0
  - -0.0
  - 6.2832
  goal:
  - 4.0
  - 0.0
  - 6.2832
- name: a05
  model: xavier
  start:
  - -2.8284
  - -2.8284
  - 7.0686
  goal:
  - 2.8284
  - 2.8284
  - 7.0686
- name: a06
  model: xavier
  start:
  - 0.0
  - -4.0
  - 7.854
  goal:
  - -0.0
  - 4.0
  - 7.854
- name: a07
  model: xavier
  start:
  - 2.8284
  - -2.8284
  - 8.6394
  goal:
  - -2.8284
  - 2.8284
  - 8.6394
