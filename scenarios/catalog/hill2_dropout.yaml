name: hill2_dropout
description: >-
  Table III: hill sequence 2 with the camera dropping out (black frames) twice, for 20 s and for 50 s (the
  paper's dropouts of 20-50 s), starting from heads pretrained on each biome's sequence 1 as Table II does;
  ALTER should fall back to LiDAR within 10 frames and serve a visual head again soon after the camera returns.
seed: 0
route:
  - {biome: hill, sequence: 2, length_m: 1650}
speed_mps: 12
duration_s: 135
camera: {width: 512, height: 384, hz: 1.4}
faults:
  - {type: camera_dropout, start_s: 15, end_s: 35}
  - {type: camera_dropout, start_s: 60, end_s: 110}
evaluation:
  - {start_s: 0, end_s: 135}
pretrained: [forest_seq1, hill_seq1]
supervised_from: [desert_seq1, snow_seq1, wetland_seq1]
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, adaptive_svm, offline_supervised, ssl_labels]
