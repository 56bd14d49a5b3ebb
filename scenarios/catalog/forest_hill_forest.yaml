name: forest_hill_forest
description: >-
  Out and back: forest sequence 2, hill sequence 2, forest sequence 2 again, from heads pretrained on each
  biome's sequence 1, with the thresholds calibrated to our encoder. On returning to the forest ALTER should
  serve its forest head again within a few frames, while ALTER w/o model selection has to relearn; F15
  scores the first 15 s after each of the three entries.
seed: 0
route:
  - {biome: forest, sequence: 2, length_m: 360}
  - {biome: hill, sequence: 2, length_m: 360}
  - {biome: forest, sequence: 2, length_m: 400}
speed_mps: 12
duration_s: 90
camera: {width: 512, height: 384, hz: 1.4}
evaluation:
  - {start_s: 0, end_s: 90}
pretrained: [forest_seq1, hill_seq1]
selection: {profile: lite0-sim}
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, ssl_labels]
