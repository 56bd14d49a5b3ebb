name: ideal
description: The renderer's framebuffer as it is, no sun shade and no camera after the lens.
shadows: null
exposure: null
white_balance: null
vignetting: 0.0
lens_blur_px: 0.0
shutter_s: 0.0
read_noise: 0.0
shot_noise: 0.0
jpeg_quality: 0
