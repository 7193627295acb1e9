# Designing for fault isolation as well as precision (issue 13; docs/optim.md,
# "Isolability"). The figure: the largest |cos| between two rows' normalised parity
# signatures (max_cos: 1 = two rows whose faults look alike; smaller = easier to tell
# which sensor failed).
#
#  testbed_8_isolable   the most precise 8 of the test bed's 12 gyros (anisotropic
#                       triads 0.03, 0.04, 0.06 deg/s) whose max_cos is at most 0.21
#                       (the 495 8-sets run from 0.202 to 0.288): trace 5.639e-4
#                       against 5.614e-4 without the constraint
#  testbed_8_precise    the same without the constraint, to compare
#  normals_isolable     single-axis gyros on the icosahedron's face normals, k = 5..8,
#                       most precise with max_cos <= 0.5: none for k < 8
#  six_max_cos          six free single-axis gyros, smallest max_cos: the Welch bound
#                       1/sqrt 5 = 0.4472 (the dodecahedron arrangement)
#  six_trace_and_cos    six free gyros, trace + 1e-3 max_cos: a tight frame (trace 2.4e-3
#                       at sigma 0.04) that is also the most isolable one
study: isolability_design
description: "Precision traded against isolability: exhaustive search and free geometry"
seed: 11
runs:
  - kind: exhaustive_search
    name: testbed_8_isolable
    mapping: {faces: table2, sigma_dps: [[0.03, 0.04, 0.06]]}
    min_size: 8
    max_size: 8
    isolability: {metric: max_cos, limit: 0.21}
  - kind: exhaustive_search
    name: testbed_8_precise
    mapping: {faces: table2, sigma_dps: [[0.03, 0.04, 0.06]]}
    min_size: 8
    max_size: 8
  - kind: exhaustive_search
    name: normals_isolable
    platform: icosahedron
    sensor: single-axis
    sigma_dps: 0.04
    min_size: 5
    max_size: 8
    isolability: {metric: max_cos, limit: 0.5}
  - kind: optimize
    name: six_max_cos
    n: 6
    sigma_dps: 0.04
    objective: max_cos
    starts: 8
  - kind: optimize
    name: six_trace_and_cos
    n: 6
    sigma_dps: 0.04
    isolability: {metric: max_cos, weight: 1.0e-3}
    starts: 8
reduced:
  runs[3].starts: 4
  runs[4].starts: 4
