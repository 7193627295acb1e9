gyroarray_add_tests(kalman_tests
  SOURCES sim_helpers.cpp allan_test.cpp chang_test.cpp dare_test.cpp filter_test.cpp model_test.cpp
          observability_test.cpp steady_state_test.cpp
  DEPS gyroarray::kalman COST 85)
