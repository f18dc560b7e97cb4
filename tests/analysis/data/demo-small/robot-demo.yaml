# The robot side of `tart demo`: every strategy matched to the simulated participants
# (`tart robot run robot-demo.yaml --matched-to data/`), the fast default model:
# the packaged tactile-v1 trunk, frozen, with a trained MC-dropout head.
kind: robot-run
name: demo
description: tart demo, matched to the simulated participants
seed: 7
layouts:
  design: design/task-fabric4afc_canonical_design.tsv
strategies: [variance, random, yoto]
model:
  weights: tactile-v1
