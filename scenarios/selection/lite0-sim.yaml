# written by alter-sim calibrate
name: lite0-sim
cd_new: 0.162
cd_lidar: 0.325
encoder: EfficientNet-Lite0 (ImageNet, frozen), 512x384 input, top half
input: [512, 384]
rule: alter/selection_calibration.py (CD_new halfway across the within/between gap, CD_LiDAR halfway between a first
  drive through a new environment and the nearest degenerate view)
measured:
  cd_new: 0.162
  cd_lidar: 0.325
  within_max: 0.14144599437713623
  within_env: hill
  between_min: 0.18291699886322021
  between_pair:
  - hill
  - wetland
  novel_max: 0.3198338747024536
  novel_env: hill
  degenerate_min:
    camera_dropout: 0.8426642417907715
    mud: 0.3307097554206848
    glare: 0.07634466886520386
  uncaught:
  - glare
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
