name: ci_pretrain_forest
description: >-
  CI-sized pretraining drive (forest sequence 3) for the regression gate's forest -> hill scenario.
seed: 0
route:
  - {biome: forest, sequence: 3, length_m: 300}
speed_mps: 8
duration_s: 32
camera: {width: 256, height: 192, hz: 1.4}
evaluation:
  - {start_s: 0, end_s: 32}
methods: [ssl_labels]
