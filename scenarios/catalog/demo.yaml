name: demo
description: >-
  make demo: from a head pretrained on another stretch of forest, drive forest into hill. When the view no longer
  looks like anything a head was trained on (farther than CD_new from every head), ALTER hands the frames to
  LiDAR, makes a hill head, trains it on the drive and serves it once it is published, ending above the LiDAR-only
  view and the model that never adapts; small images, a few minutes on 2 cores. samples.png shows each
  prediction beside the truth with the model that served it. A buffer trains the head its own frames choose and
  inference looks at the last second of frames, as in the model-selection gate scenario; the fallback beyond
  CD_new (lidar_beyond) is ours, not the paper's (which serves the nearest head up to CD_LiDAR): see
  docs/model-selection.md for the demo under both.
seed: 0
route:
  - {biome: forest, sequence: 1, length_m: 160}
  - {biome: hill, sequence: 1, length_m: 800}
speed_mps: 8
duration_s: 115
camera: {width: 256, height: 192, hz: 1.4}
evaluation:
  - {start_s: 5, end_s: 115}
pretrained: [ci_pretrain_forest]
selection: {profile: lite0-sim-256, straddle: new, inference_window_s: 1.0, lidar_beyond: cd_new}
methods: [alter, alter_no_adapt, lidar_only, ssl_labels]
