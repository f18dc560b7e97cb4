# The part of the paper's Table I (its ablation, table:experiment_acc_newdata)
# that the reproduction page (docs/reproduction.md, benchmarks/reproduction.py)
# could run on the 2-core development machine: the data-augmentation rows
# (DA, DR=0.25 and No DA) of protocols/robot-sweep-ablation.yaml, with the same
# cell labels, the four strategies at budget 25, on the synthetic fabrics with
# the fast default model, 32 random trials per cell and strategy (one
# repetition; on the development machine's 2 shared cores not every run got
# through all 32 by the deadline: docs/reproduction.md gives each n). Every run
# is independent of the others (its own label and seeds), so the grid may be run
# in several processes, a part each, with the same records. The full grid at the
# issue's size (5 cells x 4 strategies x >= 100 trials) is
#   tart robot sweep robot-sweep-ablation --out ablation --set seeds=4
# (32 trials x 4 repetitions = 128 trials a cell and strategy).
kind: robot-sweep
name: repro-table1-da
description: "Table I's DA rows (DA vs No DA at DR 0.25), reduced to 32 trials"
base: robot-default
set:
  layouts: {random: {trials: 32}}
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
