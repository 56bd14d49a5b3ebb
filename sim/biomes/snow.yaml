# Winter boreal forest: snow over the ground, a packed and rutted snow track, snow-laden dark conifers, low sun.
name: snow
terrain:
  roll_amplitude_m: 1.8
  roll_wavelength_m: 55.0
  hill_amplitude_m: 6.0
  hill_wavelength_m: 320.0
  bumps_amplitude_m: 0.05
  banks_per_km: 2.5
  bank_height_m: [1.0, 2.5]
trail:
  colors: [[0.74, 0.73, 0.72], [0.68, 0.67, 0.66], [0.79, 0.78, 0.77]]
  rut_color: [0.50, 0.46, 0.43]
  edge_softness_m: 0.5
grass:
  short_colors: [[0.90, 0.92, 0.96], [0.86, 0.89, 0.94], [0.93, 0.94, 0.97]]
  tall_colors: [[0.80, 0.82, 0.86], [0.72, 0.74, 0.76], [0.84, 0.86, 0.90]]
  dirt_color: [0.42, 0.40, 0.36]
  tall_fraction: 0.20
  patch_wavelength_m: 22.0
  short_height_m: 0.06
  tall_height_m: 0.35
  tufts_per_m2: 2.5
  verge_m: 3.0
trees:
  density_per_ha: 90.0
  height_m: [5.0, 14.0]
  trunk_color: [0.18, 0.15, 0.13]
  crown_colors: [[0.08, 0.16, 0.11], [0.52, 0.57, 0.58], [0.11, 0.20, 0.14], [0.70, 0.74, 0.76]]
  conifer_fraction: 0.92
  cluster_wavelength_m: 45.0
  crown_clusters: 5
bushes:
  density_per_ha: 20.0
  height_m: [0.3, 1.2]
  colors: [[0.76, 0.78, 0.82], [0.30, 0.30, 0.27]]
  clusters: 3
rocks:
  density_per_ha: 6.0
  height_m: [0.3, 1.3]
  colors: [[0.26, 0.26, 0.27], [0.34, 0.34, 0.35]]
logs:
  density_per_ha: 3.0
  height_m: [0.3, 0.5]
  colors: [[0.24, 0.20, 0.17]]
sky:
  zenith: [0.46, 0.58, 0.76]
  horizon: [0.84, 0.86, 0.90]
  haze_color: [0.82, 0.85, 0.90]
  haze_start_m: 50.0
  haze_end_m: 380.0
  sun_azimuth_deg: 160.0
  sun_elevation_deg: 16.0
  sun_color: [0.95, 0.94, 0.98]
  ambient: [0.52, 0.55, 0.60]
texture:
  grain_contrast: 0.22
  patch_contrast: 0.18
  texels_per_m: 10
  colour_overlap: 0.6
sequences:
  sun_azimuth_offset_deg: [-70.0, 70.0]
  sun_elevation_offset_deg: [-25.0, 15.0]
  cloud_cover: [0.0, 0.7]
  grass_dryness: [0.0, 0.5]
  foliage_dryness: [0.0, 0.2]
  wetness: [0.0, 0.6]
  dry_grass_color: [0.60, 0.56, 0.44]
  dry_foliage_color: [0.40, 0.33, 0.20]
