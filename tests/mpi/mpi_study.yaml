# Small study for the MPI tests (tests/mpi/CMakeLists.txt): Monte-Carlo runs with
# several trial chunks (split over ranks), analytic sweep points (whole run points) and
# an exhaustive search. Output must be bit-identical for any number of ranks.
study: mpi_check
description: "MPI determinism check"
seed: 7
array:
  sensors:
    - {type: az_el, azimuth_deg: 0, elevation_deg: 35.26, sigma_dps: 0.04}
    - {type: az_el, azimuth_deg: 120, elevation_deg: 35.26, sigma_dps: 0.05}
    - {type: az_el, azimuth_deg: 240, elevation_deg: 35.26, sigma_dps: 0.04}
    - {type: axis, direction: [0, 0, 1], sigma_dps: 0.03}
runs:
  - kind: analytic
    name: grid
    sweep:
      array.sensors[3].sigma_dps: [0.02, 0.03, 0.05]
  - kind: monte_carlo
    name: mc
    rate_hz: 100
    duration_s: 4
    trials: 38
    trials_per_chunk: 4
    histogram_bins: 16
    allan: true
    noise: {bias_sigma_dps: 0.01, gm_sigma_dps: 0.002, gm_tau_s: 20}
    bias_method: moving-average
    window: 51
  - kind: monte_carlo
    name: mc_sweep
    duration_s: 2
    trials: 12
    trials_per_chunk: 3
    sweep:
      noise.sigma_dps: [0.02, 0.06]
  - kind: exhaustive_search
    name: search
    platform: icosahedron
    sensor: triad
    sigma_dps: 0.04
    positions: [1]
    min_size: 1
    max_size: 3
    objective: trace
  - kind: exhaustive_search
    name: isolable
    platform: icosahedron
    sensor: single-axis
    min_size: 4
    max_size: 8
    isolability: {metric: max_cos, limit: 0.5}
