name: ng-corridor-n16
description: written by benchmarks/vs_peers.py from navground's scenario of that name
time:
  dt: 0.1
  limit: 90.0
world:
  bounds:
  - -10.0
  - 0.0
  - 30.0
  - 3.0
robots:
- name: a00
  model: xavier
  start:
  - 11.0483
  - 1.8398
  - 0.0
  goal:
  - 21.0483
  - 1.8398
  - 0.0
- name: a01
  model: xavier
  start:
  - 14.3038
  - 2.5328
  - 3.1416
  goal:
  - 4.3038
  - 2.5328
  - 3.1416
- name: a02
  model: xavier
  start:
  - 12.0553
  - 2.5738
  - 0.0
  goal:
  - 22.0553
  - 2.5738
  - 0.0
- name: a03
  model: xavier
  start:
  - 10.8977
  - 2.5418
  - 3.1416
  goal:
  - 0.8977
  - 2.5418
  - 3.1416
- name: a04
  model: xavier
  start:
  - 8.4731
  - 1.8707
  - 0.0
  goal:
  - 18.4731
  - 1.8707
  - 0.0
- name: a05
  model: xavier
  start:
  - 12.9179
  - 1.1531
  - 3.1416
  goal:
  - 2.9179
  - 1.1531
  - 3.1416
- name: a06
  model: xavier
  start:
  - 8.7517
  - 0.8926
  - 0.0
  goal:
  - 18.7517
  - 0.8926
  - 0.0
- name: a07
  model: xavier
  start:
  - 17.8355
  - 0.406
  - 3.1416
  goal:
  - 7.8355
  - 0.406
  - 3.1416
- name: a08
  model: xavier
  start:
  - 19.2733
  - 0.818
  - 0.0
  goal:
  - 29.2733
  - 0.818
  - 0.0
- name: a09
  model: xavier
  start:
  - 7.6688
  - 1.433
  - 3.1416
  goal:
  - -2.3312
  - 1.433
  - 3.1416
- name: a10
  model: xavier
  start:
  - 15.8345
  - 2.4365
  - 0.0
  goal:
  - 25.8345
  - 2.4365
  - 0.0
- name: a11
  model: xavier
  start:
  - 10.5058
  - 1.3787
  - 3.1416
  goal:
  - 0.5058
  - 1.3787
  - 3.1416
- name: a12
  model: xavier
  start:
  - 11.3609
  - 1.1784
  - 0.0
  goal:
  - 21.3609
  - 1.1784
  - 0.0
- name: a13
  model: xavier
  start:
  - 18.5119
  - 2.5082
  - 3.1416
  goal:
  - 8.5119
  - 2.5082
  - 3.1416
- name: a14
  model: xavier
  start:
  - 1.4207
  - 1.0122
  - 0.0
  goal:
  - 11.4207
  - 1.0122
  - 0.0
- name: a15
  model: xavier
  start:
  - 1.7426
  - 1.9445
  - 3.1416
  goal:
  - -8.2574
  - 1.9445
  - 3.1416
