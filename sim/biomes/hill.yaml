# Open dry hills: yellow grass, sparse trees, a light dusty trail, warm bright haze.
name: hill
terrain:
  roll_amplitude_m: 2.5
  roll_wavelength_m: 90.0
  hill_amplitude_m: 14.0
  hill_wavelength_m: 420.0
  bumps_amplitude_m: 0.10
  banks_per_km: 4.0
  bank_height_m: [2.0, 4.0]
trail:
  colors: [[0.62, 0.54, 0.40], [0.55, 0.47, 0.35], [0.68, 0.60, 0.46]]
  rut_color: [0.50, 0.42, 0.31]
  edge_softness_m: 0.8
grass:
  short_colors: [[0.66, 0.58, 0.30], [0.72, 0.63, 0.34], [0.58, 0.52, 0.27]]
  tall_colors: [[0.58, 0.48, 0.22], [0.64, 0.55, 0.26], [0.50, 0.44, 0.20]]
  dirt_color: [0.55, 0.46, 0.32]
  tall_fraction: 0.30
  patch_wavelength_m: 35.0
  short_height_m: 0.25
  tall_height_m: 0.7
  tufts_per_m2: 2.5
  verge_m: 3.0
trees:
  density_per_ha: 6.0
  height_m: [5.0, 11.0]
  trunk_color: [0.30, 0.24, 0.18]
  crown_colors: [[0.30, 0.36, 0.15], [0.40, 0.42, 0.20], [0.26, 0.32, 0.14]]
  conifer_fraction: 0.15
  cluster_wavelength_m: 80.0
  crown_clusters: 5
bushes:
  density_per_ha: 25.0
  height_m: [0.4, 1.6]
  colors: [[0.42, 0.42, 0.22], [0.50, 0.47, 0.25], [0.36, 0.38, 0.19]]
  clusters: 3
rocks:
  density_per_ha: 14.0
  height_m: [0.3, 1.6]
  colors: [[0.62, 0.58, 0.52], [0.52, 0.49, 0.44]]
logs:
  density_per_ha: 1.5
  height_m: [0.3, 0.5]
  colors: [[0.45, 0.38, 0.30]]
sky:
  zenith: [0.30, 0.55, 0.90]
  horizon: [0.72, 0.80, 0.90]
  haze_color: [0.80, 0.80, 0.76]
  haze_start_m: 90.0
  haze_end_m: 650.0
  sun_azimuth_deg: 200.0
  sun_elevation_deg: 55.0
  sun_color: [1.0, 0.95, 0.85]
  ambient: [0.45, 0.43, 0.40]
texture:
  grain_contrast: 0.5
  patch_contrast: 0.35
  texels_per_m: 10
  colour_overlap: 0.75
sequences:
  sun_azimuth_offset_deg: [-70.0, 70.0]
  sun_elevation_offset_deg: [-25.0, 15.0]
  cloud_cover: [0.0, 0.7]
  grass_dryness: [0.2, 0.8]
  foliage_dryness: [0.0, 0.3]
  wetness: [0.0, 0.5]
  dry_grass_color: [0.56, 0.54, 0.30]
  dry_foliage_color: [0.44, 0.36, 0.17]
