# The paper's ablation (its Table I: data augmentation DA and dropout rate DR
# against the four strategies) on fabrics as hard as the paper's ablation data.
# On the study's 8 fabrics (robot-sweep-ablation.yaml) every cell sits near 90 % and
# the ablation's effects cannot show; the paper's data set (Active Clothing
# Perception) gave YOTO about 49 %. This grid runs on the packaged catalogue
# `ablation-hard` (robot/fabrics/fabrics-ablation-hard.yaml, H01-H08): the hardest 8
# of a random pool, chosen before any trial of this grid ran by the rule of
# benchmarks/select_hard_fabrics.py (one touch of each platform, a nearest-centroid
# observer on the learner's own trunk features: near the paper's YOTO level);
# docs/reproduction.md shows the rule, its figures and this grid's results.
#
# 100 random layouts per cell and strategy, one repetition each: every trial is its
# own layout and seeds, and trial t is the same layout and seeds in every cell (the
# effects compare cells over the trials both ran). The learner is pinned, so that a
# new default learner or trunk does not move this grid: the paper's MC-dropout
# Inception-S head on the frozen `tactile-v1` trunk (the fast default of this
# suite's robot-default.yaml). Run it (resumable; a cell per process is fine):
#   tart robot sweep robot-sweep-ablation-hard --out ablation-hard --workers 1
kind: robot-sweep
name: paper-ablation-hard
description: "the paper's Table I on the hard fabric set (ablation-hard), 100 trials a cell"
base: robot-default.yaml
set:
  sensor: {kind: synthetic, catalogue: ablation-hard}
  layouts: {random: {trials: 100, fabrics: [H01, H02, H03, H04, H05, H06, H07, H08]}}
  strategies: [variance, entropy, random, yoto]
  budgets: [25]
  seeds: 1
  model.name: inception-s
  model.weights: tactile-v1
  model.train_layers: head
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
