name: robustness_adaptation
description: >-
  What a sensor fault does to adaptation: every fault kind at three severities on a CI-sized 70 s drive per biome
  (forest, hill, snow), each fault from 10 s to 40 s, long enough for heads trained on the faulted buffers to be
  published during the fault and to serve after it; scored during the fault and after it against the same drive
  without it, with ALTER's gain over the same heads unadapted.
scenarios: [ci_adapt_forest, ci_adapt_hill, ci_adapt_snow]
seeds: 1
set:
  faults: [{type: camera_dropout, start_s: 10, end_s: 40}]
reference: {faults: []}
parameters:
  faults.0.type: [camera_dropout, frozen_frame, mud, heavy_noise, glare, motion_blur, water_droplets,
                  lidar_dropout, dead_rings, range_noise, dust, scan_delay, odometry_drift, odometry_jump]
  faults.0.severity: [0.33, 0.66, 1.0]
robustness:
  kind: faults.0.type
  severity: faults.0.severity
  metric: miou_h
  relative_to: lidar_only
  levels: {light: 0.33, moderate: 0.66, heavy: 1.0}
  windows: {during: 0, after: 1}
