# The hard fabric set of the paper's ablation (robot-sweep-ablation-hard):
# 8 random fabrics chosen by the rule of benchmarks/select_hard_fabrics.py,
# before any trial of the ablation ran (the rule and every rung's figures:
# benchmarks/results/hard-fabrics-selection.tsv; docs/reproduction.md).
# Written by that script: do not edit (a changed parameter re-renders the
# fabric and makes another set). Each fabric's name says which one it is.
kind: fabric-catalogue
name: tart-ablation-hard
description: the hardest 8 of a random pool, as hard as the paper's ablation data
  (one-touch 4AFC near its YOTO level)
fabrics:
- id: H01
  name: interlock0000 of random_catalogue(seed 3)
  structure: interlock
  hairiness_mm: 0.002940909084653018
  waviness_mm: 0.007283745936022446
  spacing_jitter: 0.07010738828561186
  seed: 1221445427
  wales_per_cm: 12.822396919718544
  courses_per_cm: 16.41249694155599
  yarn_diameter_mm: 0.21752878087639868
  loop_length_mm: 3.0460113642369766
  dive: 0.42128630490412877
- id: H02
  name: interlock0002 of random_catalogue(seed 3)
  structure: interlock
  hairiness_mm: 0.0042303069019304805
  waviness_mm: 0.006844541673796307
  spacing_jitter: 0.04598263886738528
  seed: 1579032425
  wales_per_cm: 13.882664493322613
  courses_per_cm: 17.297320233253718
  yarn_diameter_mm: 0.21078531489185912
  loop_length_mm: 2.7577121435193774
  dive: 0.44859056938197334
- id: H03
  name: jersey0001 of random_catalogue(seed 3)
  structure: jersey
  hairiness_mm: 0.0037609880890496048
  waviness_mm: 0.016271224381336987
  spacing_jitter: 0.07635952225839954
  seed: 705799705
  wales_per_cm: 14.293681118801466
  courses_per_cm: 19.24700162655483
  yarn_diameter_mm: 0.21057033610897596
  loop_length_mm: 2.4872850935746493
  dive: 0.5039760403626194
- id: H04
  name: jersey0002 of random_catalogue(seed 3)
  structure: jersey
  hairiness_mm: 0.0031905702336220607
  waviness_mm: 0.010621726465416826
  spacing_jitter: 0.04371918605703827
  seed: 1046258618
  wales_per_cm: 13.686277681685613
  courses_per_cm: 17.333584840831815
  yarn_diameter_mm: 0.23649320665165502
  loop_length_mm: 2.711834123466365
  dive: 0.9849190333331626
- id: H05
  name: interlock0003 of random_catalogue(seed 3)
  structure: interlock
  hairiness_mm: 0.005996790991172714
  waviness_mm: 0.018889936312884038
  spacing_jitter: 0.053507793915647944
  seed: 872538021
  wales_per_cm: 13.50774535371821
  courses_per_cm: 19.565439774143364
  yarn_diameter_mm: 0.22975640342781276
  loop_length_mm: 2.1827700152606044
  dive: 0.5933072092853464
- id: H06
  name: jersey0003 of random_catalogue(seed 3)
  structure: jersey
  hairiness_mm: 0.007365027862983391
  waviness_mm: 0.01250175699909218
  spacing_jitter: 0.05617163129823692
  seed: 1246090615
  wales_per_cm: 16.705497627718643
  courses_per_cm: 22.18199714732333
  yarn_diameter_mm: 0.18699689246524334
  loop_length_mm: 2.059116835601373
  dive: 0.6257003556062364
- id: H07
  name: interlock0001 of random_catalogue(seed 3)
  structure: interlock
  hairiness_mm: 0.014334528684787991
  waviness_mm: 0.01775094691367961
  spacing_jitter: 0.02133843272046554
  seed: 988824472
  wales_per_cm: 14.879111172234278
  courses_per_cm: 21.305968048925376
  yarn_diameter_mm: 0.20655995942830963
  loop_length_mm: 2.0312537646543674
  dive: 0.28693947038829126
- id: H08
  name: jersey0000 of random_catalogue(seed 3)
  structure: jersey
  hairiness_mm: 0.006645996992429553
  waviness_mm: 0.016217074710379982
  spacing_jitter: 0.052325681226954704
  seed: 356624384
  wales_per_cm: 10.532530778502647
  courses_per_cm: 13.711241171727535
  yarn_diameter_mm: 0.2982348807761641
  loop_length_mm: 3.530947724865334
  dive: 0.9532708955884952
