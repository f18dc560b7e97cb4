# The default catalogue of synthetic fabrics: 25 denim- and cotton-like wovens,
# chosen, like the paper's, to be hard to tell apart by touch.
#
# Units: mm, threads per cm. Fields and their meaning: robot/fabrics/catalogue.py
# (FabricParams). `like: F01` copies F01's parameters and overrides the ones
# given, which is how the subtly different pairs are written; the comment on
# each such entry says what differs. Editing a fabric re-renders only it (the
# touch cache is keyed by a hash of each fabric's parameters).
#
# Difficulty knobs: the differences within the `like:` pairs, `render.noise_sd`
# and `render.gain_jitter`, and the pose ranges of the trial (robot.sensors.interface.PoseLimits).
kind: fabric-catalogue
name: tart-default-25
description: 25 denim- and cotton-like woven fabrics at the GelSight Mini's scale
render:
  noise_sd: 1.5       # pixel noise, grey levels
  gain_jitter: 0.02   # per-touch light gain SD
  shadow: false
defaults:
  flattening: 0.3
  crimp: 0.5
  twist_angle_deg: 25
  twist_pitch_mm: 0.12
  twist_depth: 0.15
  hairiness_mm: 0.004
  slub_amplitude: 0.05
  slub_length_mm: 3.0
  spacing_jitter: 0.05
  waviness_mm: 0.01
fabrics:
  # ---------------------------------------------------------------- denims
  - id: F01
    name: denim 14 oz, 3/1 right-hand twill
    weave: twill-3/1
    direction: Z
    ends_per_cm: 26
    picks_per_cm: 18
    warp_diameter_mm: 0.42
    weft_diameter_mm: 0.38
    slub_amplitude: 0.10
    hairiness_mm: 0.006
    seed: 1
  - id: F02
    like: F01           # light denim: many more, much finer ends (calibrated: 5x the first draft's difference)
    name: denim 10 oz, 3/1 right-hand twill
    ends_per_cm: 36
    picks_per_cm: 23
    warp_diameter_mm: 0.27
    seed: 2
  - id: F03
    like: F01           # same cloth, left-hand twill
    name: denim 14 oz, 3/1 left-hand twill
    direction: S
    seed: 3
  - id: F04
    like: F01           # broken twill (no diagonal line)
    name: denim 14 oz, broken twill
    weave: broken-twill
    hairiness_mm: 0.05  # hairier, smoother yarn (calibrated)
    slub_amplitude: 0.03
    seed: 4
  - id: F05
    name: stretch denim, 2/1 twill
    weave: twill-2/1
    ends_per_cm: 30
    picks_per_cm: 22
    warp_diameter_mm: 0.36
    weft_diameter_mm: 0.30
    flattening: 0.35
    slub_amplitude: 0.06
    seed: 5
  - id: F06
    like: F01           # strongly slubby yarns (calibrated)
    name: slub denim 14 oz, 3/1 twill
    slub_amplitude: 0.25
    slub_length_mm: 18.0
    seed: 6
  - id: F07
    name: light denim, 2/1 twill
    weave: twill-2/1
    ends_per_cm: 34
    picks_per_cm: 26
    warp_diameter_mm: 0.30
    weft_diameter_mm: 0.28
    seed: 7
  - id: F08
    like: F01           # much heavier: fewer, thicker yarns (calibrated)
    name: denim 18 oz, 3/1 twill
    ends_per_cm: 16
    picks_per_cm: 13
    warp_diameter_mm: 0.57
    weft_diameter_mm: 0.53
    seed: 8
  - id: F09
    name: herringbone denim
    weave: herringbone
    herringbone_period: 16  # wide chevrons (calibrated; was 8)
    ends_per_cm: 22         # coarser (calibrated; was 26 x 20, 0.40/0.36 mm)
    picks_per_cm: 17
    warp_diameter_mm: 0.46
    weft_diameter_mm: 0.42
    seed: 9
  - id: F10
    name: cotton drill, 2/1 twill
    weave: twill-2/1
    ends_per_cm: 40
    picks_per_cm: 22
    warp_diameter_mm: 0.26
    weft_diameter_mm: 0.30
    seed: 10
  # ---------------------------------------------------------------- cottons
  - id: F11
    name: cotton poplin
    weave: plain
    ends_per_cm: 48
    picks_per_cm: 26
    warp_diameter_mm: 0.19
    weft_diameter_mm: 0.26
    hairiness_mm: 0.003
    seed: 11
  - id: F12
    like: F11           # 8 % fewer ends, slightly thicker warp
    name: cotton poplin, coarser
    ends_per_cm: 44
    warp_diameter_mm: 0.21
    seed: 12
  - id: F13
    name: cotton muslin
    weave: plain
    ends_per_cm: 24
    picks_per_cm: 24
    warp_diameter_mm: 0.28
    weft_diameter_mm: 0.28
    flattening: 0.2
    spacing_jitter: 0.12
    hairiness_mm: 0.008
    seed: 13
  - id: F14
    name: cotton canvas
    weave: plain
    ends_per_cm: 17
    picks_per_cm: 15
    warp_diameter_mm: 0.52
    weft_diameter_mm: 0.55
    flattening: 0.35
    seed: 14
  - id: F15
    name: duck canvas, 2/2 basket
    weave: basket-2/2
    ends_per_cm: 22
    picks_per_cm: 20
    warp_diameter_mm: 0.40
    weft_diameter_mm: 0.40
    seed: 15
  - id: F16
    name: oxford shirting
    weave: oxford
    ends_per_cm: 36
    picks_per_cm: 18
    warp_diameter_mm: 0.24
    weft_diameter_mm: 0.42
    seed: 16
  - id: F17
    like: F16           # pinpoint oxford: finer, denser
    name: pinpoint oxford
    ends_per_cm: 40
    picks_per_cm: 20
    warp_diameter_mm: 0.22
    weft_diameter_mm: 0.38
    seed: 17
  - id: F18
    name: cotton sateen (5-end, weft-faced)
    weave: satin-5
    face: weft
    ends_per_cm: 46
    picks_per_cm: 40
    warp_diameter_mm: 0.20
    weft_diameter_mm: 0.22
    flattening: 0.4
    seed: 18
  - id: F19
    name: cotton gabardine, 2/2 twill
    weave: twill-2/2
    ends_per_cm: 44
    picks_per_cm: 24
    warp_diameter_mm: 0.25
    weft_diameter_mm: 0.27
    seed: 19
  - id: F20
    name: cotton flannel, 2/2 twill, brushed
    weave: twill-2/2
    ends_per_cm: 24
    picks_per_cm: 22
    warp_diameter_mm: 0.36
    weft_diameter_mm: 0.38
    hairiness_mm: 0.020
    twist_depth: 0.05
    seed: 20
  - id: F21
    like: F20           # less brushed
    name: cotton flannel, lightly brushed
    hairiness_mm: 0.012
    seed: 21
  - id: F22
    name: chambray
    weave: plain
    ends_per_cm: 32
    picks_per_cm: 28
    warp_diameter_mm: 0.30
    weft_diameter_mm: 0.30
    seed: 22
  - id: F23
    like: F22           # tighter twist, slightly finer weft
    name: chambray, fine weft
    weft_diameter_mm: 0.27
    twist_angle_deg: 32
    seed: 23
  - id: F24
    name: cotton twill, 2/2
    weave: twill-2/2
    ends_per_cm: 30
    picks_per_cm: 26
    warp_diameter_mm: 0.32
    weft_diameter_mm: 0.30
    seed: 24
  - id: F25
    name: cotton satin (5-end, warp-faced)
    weave: satin-5
    face: warp
    ends_per_cm: 50
    picks_per_cm: 36
    warp_diameter_mm: 0.20
    weft_diameter_mm: 0.22
    flattening: 0.4
    seed: 25
