description: Low cloud over the whole sky; no direct sun, flat grey light, a nearer haze.
sun_color: [0.28, 0.28, 0.29]
ambient: [0.50, 0.51, 0.53]
zenith: [0.56, 0.58, 0.61]
horizon: [0.72, 0.73, 0.75]
haze_color: [0.68, 0.69, 0.71]
haze_start_m: 40.0
haze_end_m: 320.0
