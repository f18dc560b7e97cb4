# The paper's ablation (its Table I: data augmentation DA and dropout rate DR
# against the four strategies), as one sweep. Rows are named as in the paper.
# The paper ran it on the Active Clothing Perception data set (8 random fabrics,
# 32 trials): robot-sweep-ablation-acp.yaml points the same grid at a replay of
# it. Here the sensor is the synthetic GelSight Mini on the study's 8 fabrics,
# and the model the fast default (robot-default.yaml); add
#   --set model.train_layers=all --set 'model.input_size=[240, 320]'
# for every layer trained at the sensor's full size (slow; the paper gives no
# input size). 32 random trials x 10 repetitions per cell and strategy: 320
# trials (the paper's percentages are whole numbers of 320 trials, of 640 in
# its No-DA row). Run it:
#   tart robot sweep robot-sweep-ablation --out ablation
#   tart analyze ablation --out ablation-report      # Table I + curves per cell
kind: robot-sweep
name: paper-ablation
description: "the paper's Table I: data augmentation x dropout rate x strategy"
base: robot-default.yaml
set:
  strategies: [variance, entropy, random, yoto]
  budgets: [25]
  seeds: 10          # 10 independent repetitions of the 32 trials (Table I's ± are SDs
                     # over the 320 pooled single trials, not over these repetitions)
cells:
  - name: "DA, DR=0.25"
    label: da025
    set: {model.augment: true, model.dropout: 0.25}
  - name: "No DA"
    label: noda
    set: {model.augment: false, model.dropout: 0.25}
  - name: "DR=0.5"
    label: dr05
    set: {model.augment: true, model.dropout: 0.5}
  - name: "DR=0.15"
    label: dr015
    set: {model.augment: true, model.dropout: 0.15}
  - name: "DR=0.05"
    label: dr005
    set: {model.augment: true, model.dropout: 0.05}
