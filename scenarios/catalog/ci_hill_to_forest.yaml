name: ci_hill_to_forest
description: >-
  Regression gate (CI-sized): from a head pretrained on another stretch of hill, drive hill into forest;
  every method, small images, a few minutes on 2 cores.
seed: 0
route:
  - {biome: hill, sequence: 1, length_m: 120}
  - {biome: forest, sequence: 1, length_m: 260}
speed_mps: 8
duration_s: 46
camera: {width: 256, height: 192, hz: 1.4}
evaluation:
  - {start_s: 5, end_s: 46}
pretrained: [ci_pretrain_hill]
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, adaptive_svm, ssl_labels]
