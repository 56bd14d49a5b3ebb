name: ci_forest_hill_forest
description: >-
  Regression gate (CI-sized) where model selection matters: heads pretrained on other stretches of forest
  and of hill (two heads with the calibrated profile), a drive forest -> hill -> forest. ALTER must serve the
  hill head on the hill and the forest head again on return; with one head for everything (no model
  selection) it falls behind in the first 15 s of each segment. A buffer trains the head its own frames
  choose and inference looks at the last second of frames (straddle and window measured in
  docs/model-selection.md).
seed: 0
route:
  - {biome: forest, sequence: 1, length_m: 100}
  - {biome: hill, sequence: 1, length_m: 170}
  - {biome: forest, sequence: 1, length_m: 170}
speed_mps: 8
duration_s: 52
camera: {width: 256, height: 192, hz: 1.4}
evaluation:
  - {start_s: 5, end_s: 52}
pretrained: [ci_pretrain_forest, ci_pretrain_hill]
selection: {profile: lite0-sim-256, straddle: new, inference_window_s: 1.0}
methods: [alter, alter_no_ms, alter_no_adapt, lidar_only, ssl_labels]
ablation_starts: first  # CI-sized: w/o model selection from the forest head only (the catalog runs it from each)
