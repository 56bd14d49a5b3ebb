# Dense mixed forest: dark-green vegetation, green grass, a dark-brown trail, soft bluish haze.
name: forest
terrain:
  roll_amplitude_m: 2.0
  roll_wavelength_m: 60.0
  hill_amplitude_m: 4.0
  hill_wavelength_m: 300.0
  bumps_amplitude_m: 0.12
  banks_per_km: 3.0
  bank_height_m: [1.5, 3.0]
trail:
  colors: [[0.30, 0.21, 0.13], [0.24, 0.17, 0.10], [0.36, 0.26, 0.17]]
  rut_color: [0.20, 0.14, 0.09]
  edge_softness_m: 0.6
grass:
  short_colors: [[0.22, 0.40, 0.12], [0.28, 0.45, 0.14], [0.18, 0.33, 0.10]]
  tall_colors: [[0.14, 0.30, 0.09], [0.20, 0.36, 0.12], [0.11, 0.24, 0.08]]
  dirt_color: [0.26, 0.22, 0.12]
  tall_fraction: 0.35
  patch_wavelength_m: 25.0
  short_height_m: 0.3
  tall_height_m: 0.8
  tufts_per_m2: 2.5
  verge_m: 3.0
trees:
  density_per_ha: 140.0
  height_m: [6.0, 16.0]
  trunk_color: [0.22, 0.16, 0.11]
  crown_colors: [[0.10, 0.25, 0.08], [0.13, 0.30, 0.10], [0.08, 0.20, 0.07], [0.20, 0.36, 0.12]]
  conifer_fraction: 0.55
  cluster_wavelength_m: 40.0
  crown_clusters: 5
bushes:
  density_per_ha: 60.0
  height_m: [0.4, 1.8]
  colors: [[0.12, 0.28, 0.09], [0.17, 0.33, 0.11], [0.22, 0.38, 0.13]]
  clusters: 3
rocks:
  density_per_ha: 8.0
  height_m: [0.3, 1.5]
  colors: [[0.38, 0.37, 0.34], [0.30, 0.30, 0.28]]
logs:
  density_per_ha: 6.0
  height_m: [0.3, 0.6]
  colors: [[0.27, 0.20, 0.13], [0.33, 0.26, 0.18]]
sky:
  zenith: [0.35, 0.52, 0.78]
  horizon: [0.70, 0.78, 0.85]
  haze_color: [0.62, 0.70, 0.76]
  haze_start_m: 60.0
  haze_end_m: 420.0
  sun_azimuth_deg: 140.0
  sun_elevation_deg: 40.0
  sun_color: [0.85, 0.82, 0.75]
  ambient: [0.35, 0.38, 0.40]
texture:
  grain_contrast: 0.55
  patch_contrast: 0.35
  texels_per_m: 10
  colour_overlap: 0.5
sequences:
  sun_azimuth_offset_deg: [-70.0, 70.0]
  sun_elevation_offset_deg: [-25.0, 15.0]
  cloud_cover: [0.0, 0.7]
  grass_dryness: [0.0, 0.6]
  foliage_dryness: [0.0, 0.4]
  wetness: [0.0, 0.8]
  dry_grass_color: [0.55, 0.47, 0.26]
  dry_foliage_color: [0.46, 0.32, 0.13]
