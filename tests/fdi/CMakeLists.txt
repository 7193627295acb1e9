gyroarray_add_tests(fdi_tests
  SOURCES cusum_test.cpp detection_test.cpp geometry_metrics_test.cpp isolation_test.cpp
          noncentral_chi2_test.cpp parity_space_test.cpp reconfiguration_test.cpp
  DEPS gyroarray::fdi COST 12)
