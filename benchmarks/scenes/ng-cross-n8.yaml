name: ng-cross-n8
description: written by benchmarks/vs_peers.py from navground's scenario of that name
time:
  dt: 0.1
  limit: 90.0
world:
  bounds:
  - -5.0
  - -5.0
  - 5.0
  - 5.0
robots:
- name: a00
  model: xavier
  start:
  - 0.0294
  - 0.1314
  - -0.0666
  goal:
  - 2.0
  - -0.5
  - -0.0666
- name: a01
  model: xavier
  start:
  - 1.922
  - 1.2651
  - -2.8296
  goal:
  - -2.0
  - -0.5
  - -2.8296
- name: a02
  model: xavier
  start:
  - 0.6037
  - 1.7685
  - 2.7754
  goal:
  - -0.5
  - 2.0
  - 2.7754
- name: a03
  model: xavier
  start:
  - -0.793
  - 1.5613
  - -1.3517
  goal:
  - -0.5
  - -2.0
  - -1.3517
- name: a04
  model: xavier
  start:
  - -1.3748
  - 0.2641
  - -0.0781
  goal:
  - 2.0
  - 0.5
  - -0.0781
- name: a05
  model: xavier
  start:
  - 1.32
  - -0.4413
  - 3.0094
  goal:
  - -2.0
  - 0.5
  - 3.0094
- name: a06
  model: xavier
  start:
  - -0.5992
  - -1.1828
  - 1.3847
  goal:
  - 0.5
  - 2.0
  - 1.3847
- name: a07
  model: xavier
  start:
  - 1.3235
  - -1.8527
  - -3.0307
  goal:
  - 0.5
  - -2.0
  - -3.0307
