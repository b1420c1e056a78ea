name: ng-corridor-n8
description: written by benchmarks/vs_peers.py from navground's scenario of that name
time:
  dt: 0.1
  limit: 90.0
world:
  bounds:
  - -5.0
  - 0.0
  - 15.0
  - 2.0
robots:
- name: a00
  model: xavier
  start:
  - 5.536
  - 0.9179
  - 0.0
  goal:
  - 10.536
  - 0.9179
  - 0.0
- name: a01
  model: xavier
  start:
  - 7.1519
  - 1.594
  - 3.1416
  goal:
  - 2.1519
  - 1.594
  - 3.1416
- name: a02
  model: xavier
  start:
  - 6.094
  - 1.594
  - 0.0
  goal:
  - 11.094
  - 1.594
  - 0.0
- name: a03
  model: xavier
  start:
  - 5.3346
  - 1.5961
  - 3.1416
  goal:
  - 0.3346
  - 1.5961
  - 3.1416
- name: a04
  model: xavier
  start:
  - 4.2318
  - 1.2692
  - 0.0
  goal:
  - 9.2318
  - 1.2692
  - 0.0
- name: a05
  model: xavier
  start:
  - 6.4589
  - 0.7688
  - 3.1416
  goal:
  - 1.4589
  - 0.7688
  - 3.1416
- name: a06
  model: xavier
  start:
  - 4.3806
  - 0.573
  - 0.0
  goal:
  - 9.3806
  - 0.573
  - 0.0
- name: a07
  model: xavier
  start:
  - 8.9177
  - 0.406
  - 3.1416
  goal:
  - 3.9177
  - 0.406
  - 3.1416
