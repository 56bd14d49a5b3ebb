name: stress_odometry_drift
description: 'Odometry drifts (yaw and translation bias growing for 20 s) and mud lands during the drift: faults
  compose.'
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
- type: odometry_drift
  start_s: 15
  end_s: 35
  severity: 0.5
- type: mud
  start_s: 20
  end_s: 30
  severity: 0.5
