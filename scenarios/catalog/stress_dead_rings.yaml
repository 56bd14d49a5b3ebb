name: stress_dead_rings
description: 'Half of the VLP-32C''s lasers dead for 30 s: sparser labels and LiDAR-only view.'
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
- type: dead_rings
  start_s: 15
  end_s: 45
  severity: 0.5
