name: lean
description: >-
  Half the paper's arithmetic per simulated second or less: each optimizer step on 5 of the buffer's 10
  frames, drawn at random (ALTER-NOTES allows 2-5), the paper's 30 steps a cycle and four-stage decoder.
training:
  batch_frames: 5
