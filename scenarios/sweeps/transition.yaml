name: transition
description: >-
  The transition rules of model selection over seeds (docs/model-selection.md, "The transition"): which head a buffer
  that straddles an environment change trains (selection.straddle: mixed, the paper's; new; neither) times the
  inference window (selection.inference_window_s: null, the paper's 10 frames, about 7 s at 1.4 Hz; or 1 s), on
  the CI-sized out-and-back drive (forest -> hill -> forest) under the calibrated thresholds it names.
scenarios: [ci_forest_hill_forest]
seeds: 3
parameters:
  selection.straddle: [mixed, new, neither]
  selection.inference_window_s: [null, 1.0]
