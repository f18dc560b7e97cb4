# The paper's robot experiment (section IV-B), as it describes it:
# Inception-S (unpretrained, so every layer is trained) with dropout 0.25,
# 10 rotated copies per sample, 10 epochs after the initial five touches and
# 10 more per round, 20 rounds (25 touches), prediction over 10 rotated
# reference copies, four strategies. The paper gives no training input size
# (only that the GelSight Mini's image is 320x240); 240x320 here is the
# sensor's size: each copy is the rotation-safe 144x192 window of the image,
# upsampled (not its corners). Its layouts are not the paper's either: IV-B
# averages "five subsets of fabrics", and the 8 hard fabrics and 32 trials
# are the human study's (IV-C); here 32 random trials over 8 fabrics.
# Slow on a CPU (minutes per round); robot-default.yaml is the fast default.
kind: robot-run
name: robot-paper
description: "the paper's configuration (slow, every layer trained each round)"
label: paper
seed: 0
layouts:
  random:
    trials: 32
    fabrics: [F01, F02, F03, F04, F05, F06, F08, F09]
strategies: [variance, entropy, random, yoto]
budgets: [7, 9, 15, 25]
model:
  name: inception-s
  dropout: 0.25
  dropout_after: [avgpool]
  train_layers: all
  input_size: [240, 320]
  augment: true
  rotations: 10
  reference_copies: 10
  epochs_initial: 10
  epochs_per_round: 10
  lr: 0.001
  mc_samples: 50
