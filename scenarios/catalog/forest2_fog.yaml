name: forest2_fog
description: >-
  A weather change within one biome: forest sequence 2 in clear light, fog rolling in over 5 s from 30 s.
  The terrain does not change, its look does; F15 scores the first 15 s after the fog starts.
seed: 0
route:
  - {biome: forest, sequence: 2, length_m: 950}
speed_mps: 12
duration_s: 75
camera: {width: 512, height: 384, hz: 1.4}
light:
  - {at_s: 30, ramp_s: 5, preset: fog}
evaluation:
  - {start_s: 0, end_s: 75}
pretrained: [forest_seq1, hill_seq1]
selection: {profile: lite0-sim}
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, ssl_labels]
