name: ci_robust_pretrain_hill
description: >-
  CI-sized pretraining drive (hill sequence 3) for the robustness sweep's hill scenario (scenarios/sweeps/robustness.yaml).
seed: 0
route:
  - {biome: hill, sequence: 3, length_m: 300}
speed_mps: 8
duration_s: 30
camera: {width: 128, height: 128, hz: 1.4}
evaluation:
  - {start_s: 0, end_s: 30}
methods: [ssl_labels]
