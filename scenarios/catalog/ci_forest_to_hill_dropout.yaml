name: ci_forest_to_hill_dropout
description: >-
  Regression gate (CI-sized): from a head pretrained on another stretch of forest, drive forest into hill
  with a 5 s camera dropout in the hill; every method, small images, a few minutes on 2 cores.
seed: 0
route:
  - {biome: forest, sequence: 1, length_m: 120}
  - {biome: hill, sequence: 1, length_m: 260}
speed_mps: 8
duration_s: 46
camera: {width: 256, height: 192, hz: 1.4}
faults:
  - {type: camera_dropout, start_s: 32, end_s: 37}
evaluation:
  - {start_s: 5, end_s: 46}
pretrained: [ci_pretrain_forest]
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, adaptive_svm, ssl_labels]
