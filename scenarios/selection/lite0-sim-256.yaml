# written by alter-sim calibrate
name: lite0-sim-256
cd_new: 0.184
cd_lidar: 0.594
encoder: EfficientNet-Lite0 (ImageNet, frozen), 256x192 input, top half
input: [256, 192]
rule: alter/selection_calibration.py (CD_new halfway across the within/between gap, CD_LiDAR halfway between a first
  drive through a new environment and the nearest degenerate view)
measured:
  cd_new: 0.184
  cd_lidar: 0.594
  within_max: 0.15259253978729248
  within_env: hill
  between_min: 0.21584081649780273
  between_pair:
  - forest
  - wetland
  novel_max: 0.3564162850379944
  novel_env: hill
  degenerate_min:
    camera_dropout: 0.831594705581665
    mud: 0.3491665720939636
    glare: 0.13282793760299683
  uncaught:
  - glare
  - mud
  windows:
    forest: 14
    hill: 14
    snow: 14
    wetland: 14
logs:
  forest:
  - forest
  - forest_seed1
  hill:
  - hill
  - hill_seed1
  snow:
  - snow
  - snow_seed1
  wetland:
  - wetland
  - wetland_seed1
