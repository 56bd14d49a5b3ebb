name: forest2_to_hill2_cd_gap
description: >-
  Sensitivity experiment, not the paper's setting: Table II's forest2_to_hill2 with CD_new moved into the gap
  that `alter-sim distances` measures between this encoder's within-biome and between-biome distances on our
  renders (largest within-biome median 0.062, smallest between-biome median 0.350, on 25 s logs of both
  sequences of each biome; midpoint 0.21, rounded to 0.2). The rule was fixed before this was run. At the
  paper's 0.45 pretraining on forest_seq1 + hill_seq1 makes one head and model selection never acts.
seed: 0
route:
  - {biome: forest, sequence: 2, length_m: 480}
  - {biome: hill, sequence: 2, length_m: 480}
speed_mps: 12
duration_s: 75
camera: {width: 512, height: 384, hz: 1.4}
evaluation:
  - {start_s: 0, end_s: 75}
pretrained: [forest_seq1, hill_seq1]
selection: {cd_new: 0.2}
methods: [alter, alter_no_adapt, lidar_only, ssl_labels]
