# The paper's model comparison (section IV-A/B): Inception-v3 with ImageNet
# weights (Inception-PT), with random initialisation (Inception-RI) and the
# small Inception-S, on the same trials, trained on all layers as the paper
# does (slow on a CPU: minutes per round for the full networks).
#
# Inception-PT needs torchvision's inception_v3 ImageNet state dict as a LOCAL
# file (nothing is downloaded): by default `inception_v3_imagenet.pth` next to
# this file; elsewhere with
#   --set model.weights=/path/to/inception_v3_google-0cc3c7bd.pth
# (that --set applies to every cell, so run the PT cell on its own file or
# copy this sweep next to the weights). A missing file stops the sweep before
# any trial starts, naming the file.
kind: robot-sweep
name: paper-models
description: "Inception-PT vs Inception-RI vs Inception-S"
base: robot-default.yaml
set:
  strategies: [variance, entropy, random, yoto]
  budgets: [25]
  model.train_layers: all
  # Inception-v3 needs at least 75x75 (robot/model/registry.py); all three cells share
  # one input so they meet the same images
  model.input_size: [96, 128]
cells:
  - name: Inception-PT
    label: pt
    set: {model.name: inception-pt, model.weights: inception_v3_imagenet.pth}
  - name: Inception-RI
    label: ri
    set: {model.name: inception-ri}
  - name: Inception-S
    label: s
    set: {model.name: inception-s}
