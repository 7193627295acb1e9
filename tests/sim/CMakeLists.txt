gyroarray_add_tests(sim_tests
  SOURCES random_test.cpp moments_test.cpp allan_test.cpp monte_carlo_test.cpp
          bias_removal_test.cpp prediction_test.cpp noise_fit_test.cpp filter_fusion_test.cpp faults_test.cpp
          detection_test.cpp walk_innovations_test.cpp
  DEPS gyroarray::sim COST 28 SLOW_COST 18)
