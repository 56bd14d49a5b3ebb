# The paper's Tables I-III (ALTER-paper.tex: tab:method_performance_comparison, tab:mixed_env, tab:sensor_failure),
# each cell as printed, under the scenario that runs it and the method that stands for the row. GANAV (RUGD), the
# better of the paper's two offline models, stands beside offline_supervised (an offline model never adapted).
# Table I has no ALTER w/o model selection row; Tables II and III no ALTER w/o adaptation or labels row.
source: ALTER-paper.tex, Tables I-III
rows: {alter: ALTER (Ours), adaptive_svm: Adaptive SVM, alter_no_adapt: ALTER w/o Adapt., alter_no_ms: ALTER w/o MS,
       offline_supervised: GANAV (RUGD), lidar_only: Lidar-Only, ssl_labels: Self-supervised Label*}
cells:
  forest_seq1:
    metrics: [miou_10, miou_h]
    methods: {alter: [0.68, 0.75], adaptive_svm: [0.35, 0.42], alter_no_adapt: [0.63, 0.69],
              offline_supervised: [0.48, 0.45], lidar_only: [0.36, 0.44], ssl_labels: [0.54, 0.59]}
  forest_seq2:
    metrics: [miou_10, miou_h]
    methods: {alter: [0.62, 0.64], adaptive_svm: [0.28, 0.34], alter_no_adapt: [0.48, 0.57],
              offline_supervised: [0.46, 0.45], lidar_only: [0.38, 0.50], ssl_labels: [0.55, 0.61]}
  hill_seq1:
    metrics: [miou_10, miou_h]
    methods: {alter: [0.71, 0.71], adaptive_svm: [0.55, 0.59], alter_no_adapt: [0.26, 0.33],
              offline_supervised: [0.12, 0.13], lidar_only: [0.52, 0.54], ssl_labels: [0.59, 0.63]}
  hill_seq2:
    metrics: [miou_10, miou_h]
    methods: {alter: [0.63, 0.68], adaptive_svm: [0.45, 0.52], alter_no_adapt: [0.26, 0.31],
              offline_supervised: [0.13, 0.18], lidar_only: [0.56, 0.58], ssl_labels: [0.61, 0.63]}
  forest2_to_hill2:
    metrics: [miou_10, miou_h, miou_10_f15, miou_h_f15]
    methods: {alter: [0.69, 0.67, 0.64, 0.66], alter_no_ms: [0.60, 0.63, 0.39, 0.52],
              adaptive_svm: [0.35, 0.39, 0.16, 0.18], offline_supervised: [0.25, 0.27, 0.18, 0.24],
              lidar_only: [0.48, 0.52, 0.44, 0.49]}
  hill2_to_forest2:
    metrics: [miou_10, miou_h, miou_10_f15, miou_h_f15]
    methods: {alter: [0.70, 0.68, 0.64, 0.66], alter_no_ms: [0.65, 0.65, 0.51, 0.58],
              adaptive_svm: [0.44, 0.46, 0.39, 0.36], offline_supervised: [0.24, 0.26, 0.18, 0.24],
              lidar_only: [0.48, 0.52, 0.44, 0.49]}
  forest2_dropout:
    metrics: [miou_10, miou_h, miou_10_f15, miou_h_f15]
    methods: {alter: [0.52, 0.59, 0.52, 0.60], alter_no_ms: [0.30, 0.34, 0.26, 0.32],
              adaptive_svm: [0.27, 0.31, 0.30, 0.35], offline_supervised: [0.42, 0.29, 0.43, 0.32],
              lidar_only: [0.40, 0.50, 0.38, 0.48]}
  hill2_dropout:
    metrics: [miou_10, miou_h, miou_10_f15, miou_h_f15]
    methods: {alter: [0.65, 0.61, 0.68, 0.60], alter_no_ms: [0.38, 0.35, 0.36, 0.34],
              adaptive_svm: [0.27, 0.30, 0.34, 0.38], offline_supervised: [0.13, 0.20, 0.12, 0.16],
              lidar_only: [0.55, 0.53, 0.52, 0.48]}
