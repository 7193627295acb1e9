# Fault detection and isolation on the thesis's 12-gyro test bed (12 triads on the
# icosahedron faces of Table 2, 36 rows, 33 parity dimensions), docs/fdi.md.
#
#  metrics         the geometry's capability: isolability, minimum detectable steps
#                  (P_fa 1e-3, P_md 1e-2), precision after the worst loss
#  step_size       a step on axis 1 of gyro 5 from 0 to 14 sigma, per-sample chi-square
#                  test, white Gaussian noise (no quantization, no bias): the simulated
#                  detection and false-alarm rates against their closed forms, and the
#                  operating characteristics at each size (scripts/plot_fdi.py)
#  isolation_2mdf  the closing-note number: correct isolation at twice the minimum
#                  detectable step (2 x 0.349263 deg/s), 20 000 trials
#  <kind>          gyro 5 failing (all three axes) in each way the engine can inject,
#                  under the thesis's motion-table maneuver (30 deg sine at 0.1 Hz),
#                  with quantization (q = 0.0697 deg/s), a turn-on bias removed by a
#                  10 s calibration window, and the window test (W = 10); ramp_cusum
#                  watches the slow ramp with the CUSUM instead
study: fdi_testbed
description: "12-gyro test bed: FDI metrics, detection against step size, one failing gyro of each fault type"
seed: 13
array: {platform: icosahedron, faces: table2, sensor: triad, sigma_dps: 0.04}
runs:
  - kind: fdi
    name: metrics
    fdi: {false_alarm_probability: 1.0e-3, missed_detection_probability: 1.0e-2, window_samples: 10}

  - kind: fdi
    name: step_size
    simulate: true
    duration_s: 10
    trials: 100
    quant_step_dps: 0
    faults:
      - {sensor: 5, axis: 1, kind: step, start_s: 2, step_dps: 0.0}
    fdi:
      test: per-sample
      false_alarm_probability: 1.0e-3
      missed_detection_probability: 1.0e-2
      roc_false_alarm: [1.0e-5, 1.0e-4, 1.0e-3, 1.0e-2, 0.05, 0.1, 0.3]
    sweep:
      faults[0].step_dps: [0.0, 0.08, 0.16, 0.24, 0.32, 0.40, 0.48, 0.56]   # 0 .. 14 sigma

  - kind: fdi
    name: isolation_2mdf
    simulate: true
    duration_s: 1.2
    trials: 20000
    quant_step_dps: 0
    faults:
      - {sensor: 5, axis: 1, kind: step, start_s: 1, step_dps: 0.698526}    # 2 x MDF
    fdi: {test: per-sample, false_alarm_probability: 1.0e-3, missed_detection_probability: 1.0e-2}

  # One failing gyro of each kind (gyro 5, every axis, from 20 s of a 60 s run).
  - kind: fdi
    name: step
    simulate: true
    duration_s: 60
    trials: 100
    noise: {bias_sigma_dps: 0.5}
    bias_method: calibration
    calibration_s: 10
    motion: {kind: sine, amplitude_deg: [30, 0, 0], frequency_hz: 0.1}
    faults: [{sensor: 5, axis: all, kind: step, start_s: 20, step_dps: 0.1}]
    fdi: {test: window, window_samples: 10, false_alarm_probability: 1.0e-3}
  - kind: fdi
    name: ramp
    simulate: true
    duration_s: 60
    trials: 100
    noise: {bias_sigma_dps: 0.5}
    bias_method: calibration
    calibration_s: 10
    motion: {kind: sine, amplitude_deg: [30, 0, 0], frequency_hz: 0.1}
    faults: [{sensor: 5, axis: all, kind: ramp, start_s: 20, ramp_dps_per_s: 0.005}]   # 0.005 deg/s per s
    fdi: {test: window, window_samples: 10, false_alarm_probability: 1.0e-3}
  - kind: fdi
    name: ramp_cusum
    simulate: true
    duration_s: 60
    trials: 100
    noise: {bias_sigma_dps: 0.5}
    bias_method: calibration
    calibration_s: 10
    motion: {kind: sine, amplitude_deg: [30, 0, 0], frequency_hz: 0.1}
    faults: [{sensor: 5, axis: all, kind: ramp, start_s: 20, ramp_dps_per_s: 0.005}]
    fdi: {test: cusum, cusum_shift_sigma: 1, cusum_arl0_samples: 1.0e5}
  - kind: fdi
    name: stuck
    simulate: true
    duration_s: 60
    trials: 100
    noise: {bias_sigma_dps: 0.5}
    bias_method: calibration
    calibration_s: 10
    motion: {kind: sine, amplitude_deg: [30, 0, 0], frequency_hz: 0.1}
    faults: [{sensor: 5, axis: all, kind: stuck, start_s: 20}]
    fdi: {test: window, window_samples: 10, false_alarm_probability: 1.0e-3}
  - kind: fdi
    name: noise
    simulate: true
    duration_s: 60
    trials: 100
    noise: {bias_sigma_dps: 0.5}
    bias_method: calibration
    calibration_s: 10
    motion: {kind: sine, amplitude_deg: [30, 0, 0], frequency_hz: 0.1}
    faults: [{sensor: 5, axis: all, kind: noise, start_s: 20, noise_sigma_dps: 0.1}]    # added 1-sigma
    fdi: {test: window, window_samples: 10, false_alarm_probability: 1.0e-3}
  - kind: fdi
    name: dropout
    simulate: true
    duration_s: 60
    trials: 100
    noise: {bias_sigma_dps: 0.5}
    bias_method: calibration
    calibration_s: 10
    motion: {kind: sine, amplitude_deg: [30, 0, 0], frequency_hz: 0.1}
    faults: [{sensor: 5, axis: all, kind: dropout, start_s: 20, duration_s: 5}]
    fdi: {test: window, window_samples: 10, false_alarm_probability: 1.0e-3}
  - kind: fdi
    name: scale
    simulate: true
    duration_s: 60
    trials: 100
    noise: {bias_sigma_dps: 0.5}
    bias_method: calibration
    calibration_s: 10
    motion: {kind: sine, amplitude_deg: [30, 0, 0], frequency_hz: 0.1}
    faults: [{sensor: 5, axis: all, kind: scale, start_s: 20, scale_change: 0.02}]  # +2 %
    fdi: {test: window, window_samples: 10, false_alarm_probability: 1.0e-3}
  - kind: fdi
    name: spikes
    simulate: true
    duration_s: 60
    trials: 100
    noise: {bias_sigma_dps: 0.5}
    bias_method: calibration
    calibration_s: 10
    motion: {kind: sine, amplitude_deg: [30, 0, 0], frequency_hz: 0.1}
    faults: [{sensor: 5, axis: all, kind: spikes, start_s: 20, spike_dps: 1.0, probability: 0.01}]
    fdi: {test: window, window_samples: 10, false_alarm_probability: 1.0e-3}

# The quick form CI runs (tests/batch/shipped_studies_test.cpp): fewer trials, a shorter
# maneuver, three step sizes.
reduced:
  runs[1].trials: 40
  runs[1].sweep.faults[0].step_dps: [0.0, 0.24, 0.4]
  runs[2].trials: 2000
  runs[3].trials: 8
  runs[4].trials: 8
  runs[5].trials: 8
  runs[6].trials: 8
  runs[7].trials: 8
  runs[8].trials: 8
  runs[9].trials: 8
  runs[10].trials: 8
