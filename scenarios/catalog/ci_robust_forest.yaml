name: ci_robust_forest
description: >-
  Robustness sweep, forest (CI-sized): a head pretrained on another stretch of forest, 20 s of forest sequence 1 at
  128x128, scored from 6 s (where scenarios/sweeps/robustness.yaml starts each fault) to the end.
seed: 0
route:
  - {biome: forest, sequence: 1, length_m: 260}
speed_mps: 8
duration_s: 20
camera: {width: 128, height: 128, hz: 1.4}
evaluation:
  - {start_s: 6, end_s: 20}
pretrained: [ci_robust_pretrain_forest]
training: {steps_per_cycle: 15}
methods: [alter, alter_no_adapt, lidar_only, adaptive_svm]
