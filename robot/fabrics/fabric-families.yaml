# The packaged catalogue of fabric families beyond weaves: weft knits, piles,
# felts and leno meshes, at the GelSight Mini's scale. Load it by name:
# `tart robot fabrics --catalogue families`, `load_catalogue("families")`,
# or `sensor: {kind: synthetic, catalogue: families}` in a run protocol.
#
# It is a separate file from `fabrics.yaml` (F01-F25) on purpose: the default
# catalogue's fabric list feeds random layouts, the study's default 8 and every
# figure in the docs, so adding fabrics to it would change them.
#
# `structure:` picks the family (robot.fabrics.catalogue.STRUCTURES); each family's fields
# and their equations are in its module's docstring: robot/fabrics/knits.py
# (jersey, rib, interlock), robot/fabrics/piles.py (velvet, corduroy, terry),
# robot/fabrics/nonwovens.py (felt, leno). Units: mm, per cm. `like:` copies
# another fabric (its structure too) and overrides the fields given.
kind: fabric-catalogue
name: tart-families
description: weft knits, cut and loop piles, felts and leno meshes at the GelSight Mini's scale
render:
  noise_sd: 1.5
  gain_jitter: 0.02
  shadow: false
defaults:
  hairiness_mm: 0.004
  waviness_mm: 0.01
fabrics:
  # ------------------------------------------------------------ weft knits
  - id: K01
    structure: jersey
    name: cotton single jersey (T-shirt)
    wales_per_cm: 14
    courses_per_cm: 19
    yarn_diameter_mm: 0.22
    loop_length_mm: 2.7
    seed: 101
  - id: K02
    like: K01           # heavier: fewer, thicker loops
    name: heavy cotton jersey
    wales_per_cm: 11
    courses_per_cm: 15
    yarn_diameter_mm: 0.30
    loop_length_mm: 3.4
    seed: 102
  - id: K03
    like: K01           # tighter: shorter loops, more courses (the subtle pair)
    name: fine tight jersey
    courses_per_cm: 21
    loop_length_mm: 2.5
    seed: 103
  - id: K04
    structure: rib
    name: 1x1 rib
    face_wales: 1
    back_wales: 1
    wales_per_cm: 12
    courses_per_cm: 16
    yarn_diameter_mm: 0.28
    loop_length_mm: 3.0
    rib_depth_mm: 0.30
    seed: 104
  - id: K05
    like: K04           # 2x2 rib
    name: 2x2 rib
    face_wales: 2
    back_wales: 2
    seed: 105
  - id: K06
    structure: interlock
    name: cotton interlock
    wales_per_cm: 16
    courses_per_cm: 22
    yarn_diameter_mm: 0.20
    loop_length_mm: 2.2
    seed: 106
  - id: K07
    like: K06           # heavier interlock
    name: heavy interlock
    wales_per_cm: 13
    courses_per_cm: 18
    yarn_diameter_mm: 0.26
    loop_length_mm: 2.7
    seed: 107
  # ------------------------------------------------------------ piles
  - id: P01
    structure: velvet
    name: cotton velvet
    tufts_per_cm: 40
    tuft_diameter_mm: 0.28
    pile_height_mm: 1.2
    lay_lean_deg: 20
    seed: 201
  - id: P02
    like: P01           # shorter, denser, more upright pile
    name: velveteen
    tufts_per_cm: 50
    tuft_diameter_mm: 0.22
    pile_height_mm: 0.8
    lay_lean_deg: 10
    seed: 202
  - id: P03
    like: P01           # pile pressed flat in places: strong lean, uneven tips
    name: crushed velvet
    pile_height_mm: 1.6
    lay_lean_deg: 50
    height_cv: 0.10
    spacing_jitter: 0.35
    seed: 203
  - id: P04
    structure: corduroy
    name: pinwale corduroy (16 wales/inch)
    wales_per_cm: 6.3
    cord_fill: 0.8
    pile_height_mm: 0.5
    seed: 204
  - id: P05
    like: P04           # standard wale
    name: corduroy (11 wales/inch)
    wales_per_cm: 4.3
    pile_height_mm: 0.8
    seed: 205
  - id: P06
    like: P04           # wide wale
    name: wide-wale corduroy (4 wales/inch)
    wales_per_cm: 1.6
    cord_fill: 0.85
    pile_height_mm: 1.2
    seed: 206
  - id: P07
    structure: terry
    name: cotton terry towel
    loops_per_cm: 10
    rows_per_cm: 9
    yarn_diameter_mm: 0.45
    loop_width_mm: 1.0
    pile_height_mm: 2.5
    height_cv: 0.03
    seed: 207
  - id: P08
    like: P07           # finer, shorter loops
    name: fine terry (hand towel)
    loops_per_cm: 12
    rows_per_cm: 11
    yarn_diameter_mm: 0.35
    loop_width_mm: 0.8
    pile_height_mm: 1.8
    seed: 208
  # ------------------------------------------------------------ nonwovens
  - id: N01
    structure: felt
    name: fine wool felt
    fibre_diameter_mm: 0.025
    fibre_run_mm: 2.0
    coverage: 3.0
    curl_per_mm: 0.6
    loft_mm: 0.10
    seed: 301
  - id: N02
    like: N01           # coarser synthetic fibres, loftier and lumpier
    name: craft acrylic felt
    fibre_diameter_mm: 0.04
    fibre_run_mm: 3.0
    coverage: 2.5
    curl_per_mm: 0.3
    loft_mm: 0.20
    waviness_mm: 0.02
    seed: 302
  - id: N03
    like: N01           # short runs, dense, pressed: very smooth
    name: pressed industrial felt
    fibre_diameter_mm: 0.03
    fibre_run_mm: 1.2
    coverage: 5.0
    loft_mm: 0.05
    seed: 303
  # ------------------------------------------------------------ open meshes
  - id: L01
    structure: leno
    name: leno curtain gauze
    pairs_per_cm: 6
    picks_per_cm: 6
    seed: 401
  - id: L02
    like: L01           # finer, denser
    name: fine marquisette
    pairs_per_cm: 10
    picks_per_cm: 12
    warp_diameter_mm: 0.18
    doup_diameter_mm: 0.18
    weft_diameter_mm: 0.20
    seed: 402
