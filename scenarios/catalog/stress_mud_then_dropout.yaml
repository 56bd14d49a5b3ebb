name: stress_mud_then_dropout
description: Mud on the lens (about a third of the image, it stays) for 15 s, then a 10 s dropout.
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
- type: mud
  start_s: 15
  end_s: 30
  severity: 0.7
- type: camera_dropout
  start_s: 35
  end_s: 45
