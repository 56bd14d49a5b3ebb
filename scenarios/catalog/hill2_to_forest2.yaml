name: hill2_to_forest2
description: >-
  Table II: hill sequence 2 into forest sequence 2, starting from heads pretrained on each biome's sequence 1;
  F15 scores the first 15 s after entering each biome.
seed: 0
route:
  - {biome: hill, sequence: 2, length_m: 480}
  - {biome: forest, sequence: 2, length_m: 480}
speed_mps: 12
duration_s: 75
camera: {width: 512, height: 384, hz: 1.4}
evaluation:
  - {start_s: 0, end_s: 75}
pretrained: [forest_seq1, hill_seq1]
supervised_from: [desert_seq1, snow_seq1, wetland_seq1]
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, adaptive_svm, offline_supervised, ssl_labels]
