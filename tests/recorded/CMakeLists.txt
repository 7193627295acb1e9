gyroarray_add_tests(recorded_tests
  SOURCES import_test.cpp check_test.cpp sync_test.cpp characterize_test.cpp fuse_test.cpp real_data_test.cpp
  DEPS gyroarray::recorded gyroarray_hdf5 fmt::fmt)
