# Study for the MPI stall and signal tests (tests/mpi/CMakeLists.txt, mpi_test.sh modes
# stall and signal): twelve Monte-Carlo run points of several trial chunks each, long enough
# (about 2.7 s on two ranks of a quiet 2-core machine, 2026-12-24; 256 trials had become
# 1.8 s as the engine got faster) for a rank to be stopped or signalled in the middle of it.
study: mpi_stall
description: "MPI stall and signal check"
seed: 11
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
      array.sensors[3].sigma_dps: [0.02, 0.05]
  - kind: monte_carlo
    name: mc
    rate_hz: 200
    duration_s: 360
    trials: 384
    trials_per_chunk: 8
    noise: {bias_sigma_dps: 0.01}
    bias_method: moving-average
    window: 51
    sweep:
      noise.sigma_dps: [0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.11, 0.12, 0.13]
