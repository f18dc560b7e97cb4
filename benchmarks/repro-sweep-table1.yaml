# The paper's Table I (its ablation, table:experiment_acc_newdata) at the size
# the reproduction page (docs/reproduction.md, benchmarks/reproduction.py) could
# run on the 2-core development machine: the five cells of
# protocols/robot-sweep-ablation.yaml (DA, DR=0.25; No DA; DR=0.5, 0.15, 0.05),
# with the same cell labels, the four strategies at budget 25, on the synthetic
# fabrics with the fast default model, 100 random trials per cell and strategy
# (one repetition; docs/reproduction.md gives each n). The first 32 layouts are
# those of a 32-trial run (one random stream), so a 32-trial run's records are
# resumed, not redone. Every cell writes under its own label with its own seeds,
# so the grid may be run in several processes, a cell or a few each (a copy of
# this file with fewer cells, same --out), with the same records. The paper's own
# size (32 trials x 10 repetitions = 320 a cell and strategy) is
#   tart robot sweep robot-sweep-ablation --out ablation
kind: robot-sweep
name: repro-table1-da
description: "Table I (DA and DR cells), 100 trials a cell and strategy"
base: robot-default
set:
  layouts: {random: {trials: 100}}
  strategies: [variance, entropy, random, yoto]
  budgets: [25]
  seeds: 1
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
