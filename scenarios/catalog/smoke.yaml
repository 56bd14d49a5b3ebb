name: smoke
description: >-
  CI-sized: a forest -> hill domain shift with one camera dropout, small images, a fresh head; a few minutes
  on a 2-core machine.
seed: 0
route:
  - {biome: forest, sequence: 1, length_m: 200}
  - {biome: hill, sequence: 1, length_m: 220}
speed_mps: 8
duration_s: 50
camera: {width: 256, height: 192, hz: 1.4}
faults:
  - {type: camera_dropout, start_s: 32, end_s: 38}
evaluation:
  - {start_s: 10, end_s: 50}
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, adaptive_svm, ssl_labels]
