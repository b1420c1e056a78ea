name: ng-cross-n32
description: written by benchmarks/vs_peers.py from navground's scenario of that name
time:
  dt: 0.1
  limit: 90.0
world:
  bounds:
  - -13.0
  - -13.0
  - 13.0
  - 13.0
robots:
- name: a00
  model: xavier
  start:
  - 0.2966
  - 1.2623
  - -0.3285
  goal:
  - 4.0
  - -3.5
  - -0.3285
- name: a01
  model: xavier
  start:
  - 0.3365
  - 3.8963
  - -2.4096
  goal:
  - -4.0
  - -3.5
  - -2.4096
- name: a02
  model: xavier
  start:
  - 0.7545
  - 2.5464
  - 2.0496
  goal:
  - -3.5
  - 4.0
  - 2.0496
- name: a03
  model: xavier
  start:
  - -0.6078
  - 2.7574
  - -1.4811
  goal:
  - -3.5
  - -4.0
  - -1.4811
- name: a04
  model: xavier
  start:
  - -1.3851
  - 1.6318
  - -0.2942
  goal:
  - 4.0
  - -2.5
  - -0.2942
- name: a05
  model: xavier
  start:
  - 1.9233
  - -1.1501
  - 2.9498
  goal:
  - -4.0
  - -2.5
  - 2.9498
- name: a06
  model: xavier
  start:
  - -0.6815
  - -2.2177
  - 1.4616
  goal:
  - -2.5
  - 4.0
  - 1.4616
- name: a07
  model: xavier
  start:
  - 2.9545
  - -3.2549
  - -2.8945
  goal:
  - -2.5
  - -4.0
  - -2.8945
- name: a08
  model: xavier
  start:
  - 3.2448
  - -1.6023
  - 1.1304
  goal:
  - 4.0
  - -1.5
  - 1.1304
- name: a09
  model: xavier
  start:
  - -1.9371
  - -0.8358
  - 2.7566
  goal:
  - -4.0
  - -1.5
  - 2.7566
- name: a10
  model: xavier
  start:
  - 2.0523
  - 2.9934
  - 2.6856
  goal:
  - -1.5
  - 4.0
  - 2.6856
- name: a11
  model: xavier
  start:
  - 0.4416
  - -0.2399
  - -1.6877
  goal:
  - -1.5
  - -4.0
  - -1.6877
- name: a12
  model: xavier
  start:
  - 0.6041
  - -1.6589
  - 0.4544
  goal:
  - 4.0
  - -0.5
  - 0.4544
- name: a13
  model: xavier
  start:
  - 4.2402
  - 2.4494
  - -2.8527
  goal:
  - -4.0
  - -0.5
  - -2.8527
- name: a14
  model: xavier
  start:
  - -3.0275
  - -1.6811
  - 1.0812
  goal:
  - -0.5
  - 4.0
  - 1.0812
- name: a15
  model: xavier
  start:
  - -3.6872
  - 1.2363
  - -0.9573
  goal:
  - -0.5
  - -4.0
  - -0.9573
- name: a16
  model: xavier
  start:
  - -3.8856
  - -0.5713
  - 0.0723
  goal:
  - 4.0
  - 0.5
  - 0.0723
- name: a17
  model: xavier
  start:
  - 2.1035
  - 4.384
  - -2.5187
  goal:
  - -4.0
  - 0.5
  - -2.5187
- name: a18
  model: xavier
  start:
  - 1.7274
  - -2.557
  - 1.8284
  goal:
  - 0.5
  - 4.0
  - 1.8284
- name: a19
  model: xavier
  start:
  - 3.3258
  - 3.529
  - -1.9868
  goal:
  - 0.5
  - -4.0
  - -1.9868
- name: a20
  model: xavier
  start:
  - 4.0313
  - -0.4054
  - 1.6478
  goal:
  - 4.0
  - 1.5
  - 1.6478
- name: a21
  model: xavier
  start:
  - 3.0003
  - 1.934
  - -2.872
  goal:
  - -4.0
  - 1.5
  - -2.872
- name: a22
  model: xavier
  start:
  - -0.8275
  - 0.4113
  - 1.3442
  goal:
  - 1.5
  - 4.0
  - 1.3442
- name: a23
  model: xavier
  start:
  - 2.7613
  - -0.0099
  - -2.1762
  goal:
  - 1.5
  - -4.0
  - -2.1762
- name: a24
  model: xavier
  start:
  - -2.6419
  - 2.1759
  - -0.3166
  goal:
  - 4.0
  - 2.5
  - -0.3166
- name: a25
  model: xavier
  start:
  - 1.4692
  - 0.316
  - -3.0839
  goal:
  - -4.0
  - 2.5
  - -3.0839
- name: a26
  model: xavier
  start:
  - -2.6413
  - 0.3461
  - 0.9449
  goal:
  - 2.5
  - 4.0
  - 0.9449
- name: a27
  model: xavier
  start:
  - 3.9969
  - 1.0125
  - -2.2439
  goal:
  - 2.5
  - -4.0
  - -2.2439
- name: a28
  model: xavier
  start:
  - 0.3787
  - -3.0657
  - 0.7025
  goal:
  - 4.0
  - 3.5
  - 0.7025
- name: a29
  model: xavier
  start:
  - -0.6715
  - -0.94
  - 2.8663
  goal:
  - -4.0
  - 3.5
  - 2.8663
- name: a30
  model: xavier
  start:
  - -1.9971
  - -2.6152
  - 1.2776
  goal:
  - 3.5
  - 4.0
  - 1.2776
- name: a31
  model: xavier
  start:
  - 1.6549
  - 1.6305
  - -1.8567
  goal:
  - 3.5
  - -4.0
  - -1.8567
