# The fast default: the paper's loop and Inception-S, with the trunk frozen
# after a per-trial batch-norm calibration and only the head trained, on
# 72x96 rotate-then-crop copies (see docs/robot-runs.md for the trade-off).
kind: robot-run
name: robot-default
description: fast default (frozen calibrated trunk, trained head), all five strategies
label: fast
seed: 0
layouts:
  random:
    trials: 32
    fabrics: [F01, F02, F03, F04, F05, F06, F08, F09]
strategies: [variance, entropy, random, toptwo, yoto]
budgets: [7, 9, 15, 25]
