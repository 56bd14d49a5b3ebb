name: wetland_seq1
description: >-
  Wetland sequence 1, 75 s: one of the three drives (desert, snow, wetland: the biomes Tables I-III never drive)
  whose perfect truth trains the offline supervised baseline of the tables' scenarios, as the paper's GANAV was
  trained on other datasets than the one it was scored on.
seed: 0
route:
  - {biome: wetland, sequence: 1, length_m: 950}
speed_mps: 12
duration_s: 75
camera: {width: 512, height: 384, hz: 1.4}
evaluation:
  - {start_s: 0, end_s: 75}
methods: [lidar_only, ssl_labels]
