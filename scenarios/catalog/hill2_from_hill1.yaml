name: hill2_from_hill1
description: >-
  Adaptation within a biome: hill sequence 2 (its own light, season and objects) from a head pretrained on hill
  sequence 1 alone; F15 is the first 15 s, "after F15" the 60 s after, where online training should have paid.
seed: 0
route:
  - {biome: hill, sequence: 2, length_m: 950}
speed_mps: 12
duration_s: 75
camera: {width: 512, height: 384, hz: 1.4}
evaluation:
  - {start_s: 0, end_s: 75}
pretrained: [hill_seq1]
methods: [alter, alter_no_adapt, lidar_only, ssl_labels]
