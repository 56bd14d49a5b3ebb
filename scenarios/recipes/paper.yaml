name: paper
description: >-
  The paper's training: every optimizer step on all 10 frames of the cycle's buffer, 30 steps a 10 s cycle,
  the four-stage U-Net decoder predicting the cost at stride 2. The schema's defaults: this recipe changes
  nothing.
training: {}
