name: hill2_dropout
description: >-
  Table III: hill sequence 2 with the camera dropping out (black frames) for 30 s; ALTER should fall back
  to LiDAR within 10 frames and serve a visual head again soon after the camera returns.
seed: 0
route:
  - {biome: hill, sequence: 2, length_m: 950}
speed_mps: 12
duration_s: 75
camera: {width: 512, height: 384, hz: 1.4}
faults:
  - {type: camera_dropout, start_s: 25, end_s: 55}
evaluation:
  - {start_s: 15, end_s: 75}
pretrained: [hill_seq1]
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, adaptive_svm, ssl_labels]
