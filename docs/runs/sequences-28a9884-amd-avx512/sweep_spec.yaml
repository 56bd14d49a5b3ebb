name: sequences
description: A biome's sequence 2 from a head pretrained on its sequence 1, three seeds.
scenarios: [forest2_from_forest1, hill2_from_hill1]
seeds: 3
