name: ci_robust_pretrain_wetland
description: >-
  CI-sized pretraining drive (wetland sequence 3) for the robustness sweep's wetland scenario (scenarios/sweeps/robustness.yaml).
seed: 0
route:
  - {biome: wetland, sequence: 3, length_m: 300}
speed_mps: 8
duration_s: 30
camera: {width: 128, height: 128, hz: 1.4}
evaluation:
  - {start_s: 0, end_s: 30}
methods: [ssl_labels]
