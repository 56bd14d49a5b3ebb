name: stress_repeated_dropouts
description: 'Three 5 s camera dropouts: ALTER falls back to LiDAR in each and returns to a visual head after.'
seed: 0
route:
- biome: forest
  sequence: 2
  length_m: 800
speed_mps: 12
duration_s: 60
camera:
  width: 512
  height: 384
  hz: 1.4
evaluation:
- start_s: 10
  end_s: 60
pretrained:
- forest_seq1
methods:
- alter
- alter_no_ms
- alter_no_adapt
- lidar_only
- adaptive_svm
- ssl_labels
faults:
- type: camera_dropout
  start_s: 15
  end_s: 20
- type: camera_dropout
  start_s: 30
  end_s: 35
- type: camera_dropout
  start_s: 45
  end_s: 50
