# Marsh: flat ground, tall straw-coloured reeds, sedge with pools of dark standing water, a black muddy track,
# willow scrub, a grey humid sky and a near haze.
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
  colors: [[0.19, 0.16, 0.12], [0.15, 0.13, 0.10], [0.24, 0.20, 0.15]]
  rut_color: [0.10, 0.09, 0.08]
  edge_softness_m: 0.7
grass:
  short_colors: [[0.34, 0.40, 0.20], [0.40, 0.44, 0.22], [0.28, 0.34, 0.18]]
  tall_colors: [[0.66, 0.58, 0.36], [0.58, 0.52, 0.32], [0.72, 0.64, 0.42]]
  dirt_color: [0.16, 0.21, 0.25]
  tall_fraction: 0.55
  patch_wavelength_m: 16.0
  short_height_m: 0.3
  tall_height_m: 0.95
trees:
  density_per_ha: 14.0
  height_m: [4.0, 10.0]
  trunk_color: [0.32, 0.29, 0.24]
  crown_colors: [[0.38, 0.44, 0.30], [0.46, 0.50, 0.36], [0.33, 0.40, 0.27]]
  conifer_fraction: 0.0
  cluster_wavelength_m: 60.0
bushes:
  density_per_ha: 80.0
  height_m: [0.6, 1.9]
  colors: [[0.30, 0.36, 0.22], [0.38, 0.42, 0.28], [0.26, 0.30, 0.19]]
rocks:
  density_per_ha: 1.5
  height_m: [0.3, 0.8]
  colors: [[0.35, 0.35, 0.33]]
logs:
  density_per_ha: 5.0
  height_m: [0.3, 0.5]
  colors: [[0.52, 0.48, 0.42], [0.40, 0.36, 0.30]]
sky:
  zenith: [0.48, 0.54, 0.62]
  horizon: [0.72, 0.75, 0.78]
  haze_color: [0.66, 0.70, 0.72]
  haze_start_m: 35.0
  haze_end_m: 300.0
  sun_azimuth_deg: 120.0
  sun_elevation_deg: 32.0
  sun_color: [0.78, 0.78, 0.76]
  ambient: [0.42, 0.44, 0.46]
texture:
  grain_contrast: 0.5
  patch_contrast: 0.45
  texels_per_m: 10
