name: lean-s4
description: >-
  The lean recipe with a three-stage decoder: 5 of the buffer's 10 frames a step, and the cost predicted at
  stride 4 and upsampled (no stride-2 stage, a third of a step's arithmetic).
training:
  batch_frames: 5
  decoder_widths: [96, 64, 32]
