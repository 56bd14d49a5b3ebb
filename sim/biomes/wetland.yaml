# Marsh: flat ground under tall dark-green reeds, sedge between pools of black standing water, a muddy track
# greened by algae, willow and alder carr crowding it, a low green-grey mist.
name: wetland
terrain:
  roll_amplitude_m: 0.8
  roll_wavelength_m: 70.0
  hill_amplitude_m: 2.0
  hill_wavelength_m: 400.0
  bumps_amplitude_m: 0.08
  banks_per_km: 1.0
  bank_height_m: [1.0, 2.0]
trail:
  colors: [[0.24, 0.21, 0.15], [0.18, 0.19, 0.12], [0.27, 0.26, 0.17]]
  rut_color: [0.08, 0.07, 0.06]
  edge_softness_m: 0.7
grass:
  short_colors: [[0.16, 0.30, 0.16], [0.20, 0.36, 0.18], [0.12, 0.24, 0.13]]
  tall_colors: [[0.10, 0.22, 0.10], [0.14, 0.27, 0.12], [0.08, 0.18, 0.08]]
  dirt_color: [0.04, 0.06, 0.08]
  tall_fraction: 0.7
  patch_wavelength_m: 14.0
  short_height_m: 0.3
  tall_height_m: 0.95
  tufts_per_m2: 2.5
  verge_m: 3.0
trees:
  density_per_ha: 110.0
  height_m: [4.0, 9.0]
  trunk_color: [0.30, 0.27, 0.22]
  crown_colors: [[0.30, 0.40, 0.26], [0.20, 0.30, 0.17], [0.44, 0.52, 0.40]]
  conifer_fraction: 0.0
  cluster_wavelength_m: 50.0
  crown_clusters: 5
bushes:
  density_per_ha: 250.0
  height_m: [0.8, 2.2]
  colors: [[0.12, 0.26, 0.12], [0.18, 0.32, 0.16], [0.10, 0.20, 0.10]]
  clusters: 3
rocks:
  density_per_ha: 1.0
  height_m: [0.3, 0.8]
  colors: [[0.30, 0.30, 0.28]]
logs:
  density_per_ha: 5.0
  height_m: [0.3, 0.5]
  colors: [[0.46, 0.42, 0.36], [0.36, 0.32, 0.27]]
sky:
  zenith: [0.52, 0.58, 0.58]
  horizon: [0.68, 0.74, 0.70]
  haze_color: [0.60, 0.68, 0.62]
  haze_start_m: 15.0
  haze_end_m: 220.0
  sun_azimuth_deg: 120.0
  sun_elevation_deg: 32.0
  sun_color: [0.70, 0.72, 0.68]
  ambient: [0.40, 0.44, 0.42]
texture:
  grain_contrast: 0.5
  patch_contrast: 0.45
  texels_per_m: 10
  colour_overlap: 0.85
sequences:
  sun_azimuth_offset_deg: [-70.0, 70.0]
  sun_elevation_offset_deg: [-25.0, 15.0]
  cloud_cover: [0.0, 0.7]
  grass_dryness: [0.0, 0.5]
  foliage_dryness: [0.0, 0.4]
  wetness: [0.0, 0.5]
  dry_grass_color: [0.58, 0.52, 0.30]
  dry_foliage_color: [0.45, 0.36, 0.17]
