name: ng-cross-n16
description: written by benchmarks/vs_peers.py from navground's scenario of that name
time:
  dt: 0.1
  limit: 90.0
world:
  bounds:
  - -7.8284
  - -7.8284
  - 7.8284
  - 7.8284
robots:
- name: a00
  model: xavier
  start:
  - 0.692
  - 1.0828
  - -0.4691
  goal:
  - 2.828
  - -1.5
  - -0.4691
- name: a01
  model: xavier
  start:
  - 1.6087
  - 2.1566
  - -2.6892
  goal:
  - -2.828
  - -1.5
  - -2.6892
- name: a02
  model: xavier
  start:
  - 0.226
  - 2.4669
  - 2.1295
  goal:
  - -1.5
  - 2.828
  - 2.1295
- name: a03
  model: xavier
  start:
  - -1.1722
  - 2.3329
  - -1.3475
  goal:
  - -1.5
  - -2.828
  - -1.3475
- name: a04
  model: xavier
  start:
  - -0.8085
  - 0.9686
  - -0.2603
  goal:
  - 2.828
  - -0.5
  - -0.2603
- name: a05
  model: xavier
  start:
  - 1.5355
  - -0.7178
  - 2.9786
  goal:
  - -2.828
  - -0.5
  - 2.9786
- name: a06
  model: xavier
  start:
  - -1.0048
  - -1.7517
  - 1.3548
  goal:
  - -0.5
  - 2.828
  - 1.3548
- name: a07
  model: xavier
  start:
  - 1.7689
  - -2.2832
  - -2.8426
  goal:
  - -0.5
  - -2.828
  - -2.8426
- name: a08
  model: xavier
  start:
  - 2.9384
  - -0.8663
  - 1.697
  goal:
  - 2.828
  - 0.5
  - 1.697
- name: a09
  model: xavier
  start:
  - -1.3101
  - -0.3438
  - 2.9189
  goal:
  - -2.828
  - 0.5
  - 2.9189
- name: a10
  model: xavier
  start:
  - 2.0624
  - 0.7127
  - 2.3434
  goal:
  - 0.5
  - 2.828
  - 2.3434
- name: a11
  model: xavier
  start:
  - 0.0772
  - -0.1669
  - -1.5998
  goal:
  - 0.5
  - -2.828
  - -1.5998
- name: a12
  model: xavier
  start:
  - 0.3904
  - -1.5409
  - 0.5636
  goal:
  - 2.828
  - 1.5
  - 0.5636
- name: a13
  model: xavier
  start:
  - 2.9701
  - 1.8371
  - -2.8348
  goal:
  - -2.828
  - 1.5
  - -2.8348
- name: a14
  model: xavier
  start:
  - -2.4371
  - -1.189
  - 1.0255
  goal:
  - 1.5
  - 2.828
  - 1.0255
- name: a15
  model: xavier
  start:
  - -2.2742
  - 0.8477
  - -1.0168
  goal:
  - 1.5
  - -2.828
  - -1.0168
