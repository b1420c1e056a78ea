name: ng-antipodal-n32
description: written by benchmarks/vs_peers.py from navground's scenario of that name
time:
  dt: 0.1
  limit: 88.72428412922528
world:
  bounds:
  - -9.1811
  - -9.1811
  - 9.1811
  - 9.1811
robots:
- name: a00
  model: xavier
  start:
  - 7.1811
  - 0.0
  - 3.1416
  goal:
  - -7.1811
  - -0.0
  - 3.1416
- name: a01
  model: xavier
  start:
  - 7.0431
  - 1.401
  - 3.3379
  goal:
  - -7.0431
  - -1.401
  - 3.3379
- name: a02
  model: xavier
  start:
  - 6.6344
  - 2.7481
  - 3.5343
  goal:
  - -6.6344
  - -2.7481
  - 3.5343
- name: a03
  model: xavier
  start:
  - 5.9708
  - 3.9896
  - 3.7306
  goal:
  - -5.9708
  - -3.9896
  - 3.7306
- name: a04
  model: xavier
  start:
  - 5.0778
  - 5.0778
  - 3.927
  goal:
  - -5.0778
  - -5.0778
  - 3.927
- name: a05
  model: xavier
  start:
  - 3.9896
  - 5.9708
  - 4.1233
  goal:
  - -3.9896
  - -5.9708
  - 4.1233
- name: a06
  model: xavier
  start:
  - 2.7481
  - 6.6344
  - 4.3197
  goal:
  - -2.7481
  - -6.6344
  - 4.3197
- name: a07
  model: xavier
  start:
  - 1.401
  - 7.0431
  - 4.516
  goal:
  - -1.401
  - -7.0431
  - 4.516
- name: a08
  model: xavier
  start:
  - 0.0
  - 7.1811
  - 4.7124
  goal:
  - -0.0
  - -7.1811
  - 4.7124
- name: a09
  model: xavier
  start:
  - -1.401
  - 7.0431
  - 4.9087
  goal:
  - 1.401
  - -7.0431
  - 4.9087
- name: a10
  model: xavier
  start:
  - -2.7481
  - 6.6344
  - 5.1051
  goal:
  - 2.7481
  - -6.6344
  - 5.1051
- name: a11
  model: xavier
  start:
  - -3.9896
  - 5.9708
  - 5.3014
  goal:
  - 3.9896
  - -5.9708
  - 5.3014
- name: a12
  model: xavier
  start:
  - -5.0778
  - 5.0778
  - 5.4978
  goal:
  - 5.0778
  - -5.0778
  - 5.4978
- name: a13
  model: xavier
  start:
  - -5.9708
  - 3.9896
  - 5.6941
  goal:
  - 5.9708
  - -3.9896
  - 5.6941
- name: a14
  model: xavier
  start:
  - -6.6344
  - 2.7481
  - 5.8905
  goal:
  - 6.6344
  - -2.7481
  - 5.8905
- name: a15
  model: xavier
  start:
  - -7.0431
  - 1.401
  - 6.0868
  goal:
  - 7.0431
  - -1.401
  - 6.0868
- name: a16
  model: xavier
  start:
  - -7.1811
  - -0.0
  - 6.2832
  goal:
  - 7.1811
  - 0.0
  - 6.2832
- name: a17
  model: xavier
  start:
  - -7.0431
  - -1.401
  - 6.4795
  goal:
  - 7.0431
  - 1.401
  - 6.4795
- name: a18
  model: xavier
  start:
  - -6.6344
  - -2.7481
  - 6.6759
  goal:
  - 6.6344
  - 2.7481
  - 6.6759
- name: a19
  model: xavier
  start:
  - -5.9708
  - -3.9896
  - 6.8722
  goal:
  - 5.9708
  - 3.9896
  - 6.8722
- name: a20
  model: xavier
  start:
  - -5.0778
  - -5.0778
  - 7.0686
  goal:
  - 5.0778
  - 5.0778
  - 7.0686
- name: a21
  model: xavier
  start:
  - -3.9896
  - -5.9708
  - 7.2649
  goal:
  - 3.9896
  - 5.9708
  - 7.2649
- name: a22
  model: xavier
  start:
  - -2.7481
  - -6.6344
  - 7.4613
  goal:
  - 2.7481
  - 6.6344
  - 7.4613
- name: a23
  model: xavier
  start:
  - -1.401
  - -7.0431
  - 7.6576
  goal:
  - 1.401
  - 7.0431
  - 7.6576
- name: a24
  model: xavier
  start:
  - 0.0
  - -7.1811
  - 7.854
  goal:
  - -0.0
  - 7.1811
  - 7.854
- name: a25
  model: xavier
  start:
  - 1.401
  - -7.0431
  - 8.0503
  goal:
  - -1.401
  - 7.0431
  - 8.0503
- name: a26
  model: xavier
  start:
  - 2.7481
  - -6.6344
  - 8.2467
  goal:
  - -2.7481
  - 6.6344
  - 8.2467
- name: a27
  model: xavier
  start:
  - 3.9896
  - -5.9708
  - 8.443
  goal:
  - -3.9896
  - 5.9708
  - 8.443
- name: a28
  model: xavier
  start:
  - 5.0778
  - -5.0778
  - 8.6394
  goal:
  - -5.0778
  - 5.0778
  - 8.6394
- name: a29
  model: xavier
  start:
  - 5.9708
  - -3.9896
  - 8.8357
  goal:
  - -5.9708
  - 3.9896
  - 8.8357
- name: a30
  model: xavier
  start:
  - 6.6344
  - -2.7481
  - 9.0321
  goal:
  - -6.6344
  - 2.7481
  - 9.0321
- name: a31
  model: xavier
  start:
  - 7.0431
  - -1.4009
  - 9.2284
  goal:
  - -7.0431
  - 1.4009
  - 9.2284
