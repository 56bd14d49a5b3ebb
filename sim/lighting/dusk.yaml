description: The sun a few degrees above the horizon, orange; a dim blue sky, a glowing horizon.
sun_elevation_deg: 4.0
sun_color: [0.95, 0.52, 0.28]
ambient: [0.20, 0.18, 0.22]
zenith: [0.14, 0.18, 0.36]
horizon: [0.86, 0.52, 0.34]
haze_color: [0.52, 0.40, 0.40]
