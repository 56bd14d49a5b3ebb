name: forest_seq1
description: >-
  Table I: forest sequence 1, 45 s of adaptation then 30 s evaluated, starting from a head pretrained on
  both sequences of the hill biome.
seed: 0
route:
  - {biome: forest, sequence: 1, length_m: 950}
speed_mps: 12
duration_s: 75
camera: {width: 512, height: 384, hz: 1.4}
evaluation:
  - {start_s: 45, end_s: 75}
pretrained: [hill_seq1, hill_seq2]
supervised_from: [desert_seq1, snow_seq1, wetland_seq1]
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, adaptive_svm, offline_supervised, ssl_labels]
