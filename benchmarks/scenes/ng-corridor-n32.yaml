name: ng-corridor-n32
description: written by benchmarks/vs_peers.py from navground's scenario of that name
time:
  dt: 0.1
  limit: 90.0
world:
  bounds:
  - -20.0
  - 0.0
  - 60.0
  - 3.0
robots:
- name: a00
  model: xavier
  start:
  - 21.9525
  - 1.7785
  - 0.0
  goal:
  - 41.9525
  - 1.7785
  - 0.0
- name: a01
  model: xavier
  start:
  - 28.6076
  - 2.5328
  - 3.1416
  goal:
  - 8.6076
  - 2.5328
  - 3.1416
- name: a02
  model: xavier
  start:
  - 24.1105
  - 2.5738
  - 0.0
  goal:
  - 44.1105
  - 2.5738
  - 0.0
- name: a03
  model: xavier
  start:
  - 21.7953
  - 2.5418
  - 3.1416
  goal:
  - 1.7953
  - 2.5418
  - 3.1416
- name: a04
  model: xavier
  start:
  - 16.9887
  - 1.9238
  - 0.0
  goal:
  - 36.9887
  - 1.9238
  - 0.0
- name: a05
  model: xavier
  start:
  - 25.8494
  - 1.1194
  - 3.1416
  goal:
  - 5.8494
  - 1.1194
  - 3.1416
- name: a06
  model: xavier
  start:
  - 17.5035
  - 0.8926
  - 0.0
  goal:
  - 37.5035
  - 0.8926
  - 0.0
- name: a07
  model: xavier
  start:
  - 35.6709
  - 0.406
  - 3.1416
  goal:
  - 15.6709
  - 0.406
  - 3.1416
- name: a08
  model: xavier
  start:
  - 38.5465
  - 0.818
  - 0.0
  goal:
  - 58.5465
  - 0.818
  - 0.0
- name: a09
  model: xavier
  start:
  - 15.3377
  - 1.433
  - 3.1416
  goal:
  - -4.6623
  - 1.433
  - 3.1416
- name: a10
  model: xavier
  start:
  - 31.4968
  - 2.5384
  - 0.0
  goal:
  - 51.4968
  - 2.5384
  - 0.0
- name: a11
  model: xavier
  start:
  - 21.1558
  - 1.4399
  - 3.1416
  goal:
  - 1.1558
  - 1.4399
  - 3.1416
- name: a12
  model: xavier
  start:
  - 22.7218
  - 1.1784
  - 0.0
  goal:
  - 42.7218
  - 1.1784
  - 0.0
- name: a13
  model: xavier
  start:
  - 37.0239
  - 2.5082
  - 3.1416
  goal:
  - 17.0239
  - 2.5082
  - 3.1416
- name: a14
  model: xavier
  start:
  - 2.8414
  - 1.0122
  - 0.0
  goal:
  - 22.8414
  - 1.0122
  - 0.0
- name: a15
  model: xavier
  start:
  - 3.4852
  - 1.9445
  - 3.1416
  goal:
  - -16.5148
  - 1.9445
  - 3.1416
- name: a16
  model: xavier
  start:
  - 0.8087
  - 1.1047
  - 0.0
  goal:
  - 20.8087
  - 1.1047
  - 0.0
- name: a17
  model: xavier
  start:
  - 33.3048
  - 2.594
  - 3.1416
  goal:
  - 13.3048
  - 2.594
  - 3.1416
- name: a18
  model: xavier
  start:
  - 31.1263
  - 0.4211
  - 0.0
  goal:
  - 51.1263
  - 0.4211
  - 0.0
- name: a19
  model: xavier
  start:
  - 34.8005
  - 2.594
  - 3.1416
  goal:
  - 14.8005
  - 2.594
  - 3.1416
- name: a20
  model: xavier
  start:
  - 39.1447
  - 1.4208
  - 0.0
  goal:
  - 59.1447
  - 1.4208
  - 0.0
- name: a21
  model: xavier
  start:
  - 32.1901
  - 2.3761
  - 3.1416
  goal:
  - 12.1901
  - 2.3761
  - 3.1416
- name: a22
  model: xavier
  start:
  - 18.4592
  - 1.5614
  - 0.0
  goal:
  - 38.4592
  - 1.5614
  - 0.0
- name: a23
  model: xavier
  start:
  - 31.3408
  - 1.8425
  - 3.1416
  goal:
  - 11.3408
  - 1.8425
  - 3.1416
- name: a24
  model: xavier
  start:
  - 4.731
  - 2.1619
  - 0.0
  goal:
  - 24.731
  - 2.1619
  - 0.0
- name: a25
  model: xavier
  start:
  - 25.5832
  - 1.7798
  - 3.1416
  goal:
  - 5.5832
  - 1.7798
  - 3.1416
- name: a26
  model: xavier
  start:
  - 5.7341
  - 1.6121
  - 0.0
  goal:
  - 25.7341
  - 1.6121
  - 0.0
- name: a27
  model: xavier
  start:
  - 37.7868
  - 2.2758
  - 3.1416
  goal:
  - 17.7868
  - 2.2758
  - 3.1416
- name: a28
  model: xavier
  start:
  - 20.8739
  - 0.406
  - 0.0
  goal:
  - 40.8739
  - 0.406
  - 0.0
- name: a29
  model: xavier
  start:
  - 16.544
  - 1.3677
  - 3.1416
  goal:
  - -3.456
  - 1.3677
  - 3.1416
- name: a30
  model: xavier
  start:
  - 10.5822
  - 0.559
  - 0.0
  goal:
  - 30.5822
  - 0.559
  - 0.0
- name: a31
  model: xavier
  start:
  - 30.7982
  - 2.3296
  - 3.1416
  goal:
  - 10.7982
  - 2.3296
  - 3.1416
