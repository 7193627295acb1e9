# Study for the SIGKILL test (tests/batch/kill_test.sh): 24 short Monte-Carlo run
# points, so a run can be killed between and during checkpoints. The kills come after
# 0.3 + 0.7 + 1.1 + 0.2 + 0.9 s of successive resumed runs, so the study must take well
# over that: 5.1 s on the 2-core build machine (384 trials a point; with 128 it took
# 2.1 s once the simulation got faster in stop 28, and a resumed round could finish
# before its kill).
study: kill_check
description: "killed-run recovery check"
seed: 11
array:
  sensors:
    - {type: az_el, azimuth_deg: 0, elevation_deg: 35.26, sigma_dps: 0.04}
    - {type: az_el, azimuth_deg: 120, elevation_deg: 35.26, sigma_dps: 0.04}
    - {type: az_el, azimuth_deg: 240, elevation_deg: 35.26, sigma_dps: 0.04}
    - {type: axis, direction: [0, 0, 1], sigma_dps: 0.03}
runs:
  - kind: monte_carlo
    name: mc
    rate_hz: 100
    duration_s: 600
    trials: 384
    noise: {bias_walk_dps_rt_s: 1.0e-4}
    bias_method: moving-average
    window: 101
    sweep:
      noise.sigma_dps: {from: 0.01, to: 0.24, step: 0.01}
