name: ci_pretrain_hill
description: >-
  CI-sized pretraining drive (hill sequence 3) for the regression gate's hill -> forest scenario.
seed: 0
route:
  - {biome: hill, sequence: 3, length_m: 300}
speed_mps: 8
duration_s: 32
camera: {width: 256, height: 192, hz: 1.4}
evaluation:
  - {start_s: 0, end_s: 32}
methods: [ssl_labels]
