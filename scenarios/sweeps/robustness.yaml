name: robustness
description: >-
  Every sensor fault at three severities (light 0.33, moderate 0.66, heavy 1.0) on one CI-sized scenario per
  biome, each fault from 6 s to the end of the 20 s drive, scored against the same drive without it: the
  resilience rate (mIoU-H under the fault / clean, Robo3D) and the corruption error relative to LiDAR-only
  (ImageNet-C), per method.
scenarios: [ci_robust_forest, ci_robust_hill, ci_robust_snow, ci_robust_desert, ci_robust_wetland]
seeds: 1
set:
  faults: [{type: camera_dropout, start_s: 6, end_s: 20}]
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
