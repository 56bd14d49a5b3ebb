name: atv
description: >
  A machine-vision camera on the ATV: the sun's shade drawn 5-110 m ahead, auto exposure and white balance with
  their lag, a little vignetting and lens softness, motion blur over a 4 ms shutter, sensor noise and JPEG.
shadows: {map_px: 2048, half_m: 60.0, ahead_m: 50.0}
exposure: {target: 0.18, lag_s: 0.6, ev_range: [-2.0, 2.5]}
white_balance: {strength: 0.35, lag_s: 1.0, cast_sigma: 0.06}
vignetting: 0.35
lens_blur_px: 0.6
shutter_s: 0.004
read_noise: 0.004
shot_noise: 0.012
jpeg_quality: 88
