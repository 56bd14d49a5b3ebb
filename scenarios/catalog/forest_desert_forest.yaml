name: forest_desert_forest
description: >-
  Out and back through a biome never seen before: forest sequence 2, the red-sand desert, forest again, from
  heads pretrained on forest and hill. Under lite0-sim the desert's buffers lie within CD_new of the hill
  head's bank (0.08-0.16, docs/tables.md) and train the hill head rather than make a desert head; ALTER must
  serve the forest head again on return. F15 scores the first 15 s after each entry.
seed: 0
route:
  - {biome: forest, sequence: 2, length_m: 360}
  - {biome: desert, sequence: 1, length_m: 360}
  - {biome: forest, sequence: 2, length_m: 400}
speed_mps: 12
duration_s: 90
camera: {width: 512, height: 384, hz: 1.4}
evaluation:
  - {start_s: 0, end_s: 90}
pretrained: [forest_seq1, hill_seq1]
selection: {profile: lite0-sim}
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, ssl_labels]
