description: Low warm sun an hour before sunset; long light, a warm haze.
sun_elevation_deg: 12.0
sun_color: [1.00, 0.78, 0.50]
ambient: [0.28, 0.26, 0.26]
zenith: [0.30, 0.44, 0.70]
horizon: [0.90, 0.76, 0.58]
haze_color: [0.80, 0.70, 0.58]
