# The human study of "What Matters for Active Texture Recognition With
# Vision-Based Tactile Sensors" (section IV-C): ten participants, 8 of 25
# fabrics (those the network confused most), each the reference four times
# with its match once in each of the four positions: 32 trials.
kind: human-study
name: paper-human-study
description: >
  Blindfolded participants explore a reference and four comparison fabrics
  with one fingertip and say which comparison is the reference's fabric.
  No feedback. Touches are counted as visits (each switch between objects is
  a new touch) and coded from video.
task: fabric4afc
participants: 10
seed: 7
fabrics:
  # The paper selected the 8 most-confused of its 25 fabrics; with a catalogue
  # and the network's confusion matrix, `tart design --catalogue --confusion`
  # repeats that choice. These are the ids used when none are given.
  ids: [F01, F02, F03, F04, F05, F06, F07, F08]
  k: 8
design:
  repeats_per_reference: 4
  counterbalance: williams
  minimise_swaps: true
  constraints:
    no_repeat_reference: true
    max_match_position_run: null
session:
  blindfolded: true
  exploration: one fingertip (index or middle finger)
  response: verbal
  feedback: false
  touch_coding: [live, video]
  screening:
    test: two-point discrimination
    threshold_mm: 2.0
    required: true
