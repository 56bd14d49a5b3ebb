description: Thick ground fog; objects fade out within a few tens of metres, the sky is a white-grey wall.
sun_color: [0.22, 0.22, 0.22]
ambient: [0.55, 0.56, 0.57]
zenith: [0.74, 0.75, 0.76]
horizon: [0.80, 0.81, 0.82]
haze_color: [0.78, 0.79, 0.80]
haze_start_m: 4.0
haze_end_m: 75.0
