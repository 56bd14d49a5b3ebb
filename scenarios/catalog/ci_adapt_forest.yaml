name: ci_adapt_forest
description: >-
  Adaptation under faults, forest (CI-sized): a head pretrained on another stretch of forest, 70 s of forest sequence 1
  at 128x128, scored during the fault scenarios/sweeps/robustness_adaptation.yaml scripts (10-40 s: heads trained
  on faulted buffers are published from 35 s) and after it (40-70 s: those heads serve, then clean ones from 65 s).
seed: 0
route:
  - {biome: forest, sequence: 1, length_m: 600}
speed_mps: 8
duration_s: 70
camera: {width: 128, height: 128, hz: 1.4}
evaluation:
  - {start_s: 10, end_s: 40}
  - {start_s: 40, end_s: 70}
pretrained: [ci_robust_pretrain_forest]
training: {steps_per_cycle: 15}
methods: [alter, alter_no_adapt, lidar_only, adaptive_svm]
