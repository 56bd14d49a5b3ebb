name: ci_adapt_snow
description: >-
  Adaptation under faults, snow (CI-sized): a head pretrained on another stretch of snow, 70 s of snow sequence 1
  at 128x128, scored during the fault scenarios/sweeps/robustness_adaptation.yaml scripts (10-40 s: heads trained
  on faulted buffers are published from 35 s) and after it (40-70 s: those heads serve, then clean ones from 65 s).
seed: 0
route:
  - {biome: snow, sequence: 1, length_m: 600}
speed_mps: 8
duration_s: 70
camera: {width: 128, height: 128, hz: 1.4}
evaluation:
  - {start_s: 10, end_s: 40}
  - {start_s: 40, end_s: 70}
pretrained: [ci_robust_pretrain_snow]
training: {steps_per_cycle: 15}
methods: [alter, alter_no_adapt, lidar_only, adaptive_svm]
