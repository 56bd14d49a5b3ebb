# The paper's thresholds (ALTER, section III-C), set on its own encoder and data.
name: paper
cd_new: 0.45
cd_lidar: 0.75
encoder: the paper's (not ours)
rule: as published
