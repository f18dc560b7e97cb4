# The fast default: the paper's loop and Inception-S, with a frozen trunk and
# only the MC-dropout head trained, on 72x96 rotate-then-crop copies (see
# docs/robot-runs.md for the trade-off). The trunk is the packaged tactile-v1,
# pretrained on synthetic touches of every fabric family (docs/robot-pretraining.md);
# `weights: null` gives the random, batch-norm-calibrated trunk it replaced.
kind: robot-run
name: robot-default
description: fast default (frozen tactile-v1 trunk, trained head), all five strategies
label: fast
seed: 0
layouts:
  random:
    trials: 32
    fabrics: [F01, F02, F03, F04, F05, F06, F08, F09]
strategies: [variance, entropy, random, toptwo, yoto]
budgets: [7, 9, 15, 25]
model:
  weights: tactile-v1
