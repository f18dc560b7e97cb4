# One cell of the paper's ablation (the suite's Table I): data augmentation true, dropout rate 0.25.
# The paper ran its ablations on the Active Clothing Perception data set: point
# the sensor at it with  sensor: {kind: replay, path: ...}.  The model is the
# fast default; set  model: {train_layers: all, input_size: [240, 320]}  to
# train every layer, as the paper does, at the sensor's full size (the paper
# gives no input size).
kind: robot-run
name: robot-ablation-dr025
description: ablation, data augmentation true, dropout rate 0.25
label: dr025
seed: 0
layouts:
  random:
    trials: 32
    fabrics: [F01, F02, F03, F04, F05, F06, F08, F09]
strategies: [variance, entropy, random, yoto]
budgets: [25]
model:
  augment: true
  dropout: 0.25
