# Red-sand desert: rust-red sand with dry scrub, red sandstone boulders, a pale packed track, a hot dusty sky.
name: desert
terrain:
  roll_amplitude_m: 1.6
  roll_wavelength_m: 45.0
  hill_amplitude_m: 9.0
  hill_wavelength_m: 500.0
  bumps_amplitude_m: 0.06
  banks_per_km: 2.0
  bank_height_m: [1.0, 2.5]
trail:
  colors: [[0.78, 0.56, 0.40], [0.72, 0.50, 0.35], [0.83, 0.62, 0.46]]
  rut_color: [0.62, 0.40, 0.27]
  edge_softness_m: 1.0
grass:
  short_colors: [[0.70, 0.36, 0.20], [0.76, 0.42, 0.24], [0.64, 0.31, 0.17]]
  tall_colors: [[0.52, 0.48, 0.33], [0.46, 0.44, 0.30], [0.58, 0.52, 0.36]]
  dirt_color: [0.55, 0.26, 0.15]
  tall_fraction: 0.15
  patch_wavelength_m: 18.0
  short_height_m: 0.05
  tall_height_m: 0.45
  tufts_per_m2: 2.5
  verge_m: 3.0
trees:
  density_per_ha: 1.5
  height_m: [3.0, 6.0]
  trunk_color: [0.40, 0.33, 0.25]
  crown_colors: [[0.42, 0.46, 0.30], [0.36, 0.40, 0.26]]
  conifer_fraction: 0.0
  cluster_wavelength_m: 120.0
  crown_clusters: 5
bushes:
  density_per_ha: 70.0
  height_m: [0.3, 1.2]
  colors: [[0.46, 0.46, 0.32], [0.55, 0.52, 0.36], [0.40, 0.40, 0.28]]
  clusters: 3
rocks:
  density_per_ha: 32.0
  height_m: [0.3, 2.2]
  colors: [[0.58, 0.28, 0.18], [0.66, 0.34, 0.22], [0.48, 0.24, 0.16]]
logs:
  density_per_ha: 1.0
  height_m: [0.2, 0.4]
  colors: [[0.62, 0.58, 0.52]]
sky:
  zenith: [0.36, 0.56, 0.86]
  horizon: [0.90, 0.78, 0.64]
  haze_color: [0.88, 0.72, 0.58]
  haze_start_m: 70.0
  haze_end_m: 520.0
  sun_azimuth_deg: 170.0
  sun_elevation_deg: 65.0
  sun_color: [1.0, 0.95, 0.86]
  ambient: [0.46, 0.40, 0.36]
texture:
  grain_contrast: 0.35
  patch_contrast: 0.30
  texels_per_m: 10
  colour_overlap: 0.75
sequences:
  sun_azimuth_offset_deg: [-70.0, 70.0]
  sun_elevation_offset_deg: [-25.0, 15.0]
  cloud_cover: [0.0, 0.7]
  grass_dryness: [0.0, 0.6]
  foliage_dryness: [0.0, 0.5]
  wetness: [0.0, 0.4]
  dry_grass_color: [0.80, 0.50, 0.34]
  dry_foliage_color: [0.52, 0.43, 0.27]
