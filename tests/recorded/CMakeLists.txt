gyroarray_add_tests(recorded_tests
  SOURCES check_test.cpp sync_test.cpp characterize_test.cpp fuse_test.cpp real_data_test.cpp
          fuse_kalman_test.cpp parity_test.cpp
  DEPS gyroarray::io gyroarray_hdf5 fmt::fmt COST 14)
# The command-line reproducers of issue 16 (exit codes, messages, no outputs left behind).
if(TARGET gyroarray)
  add_test(NAME recorded_cli_hostile
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_hostile_test.sh $<TARGET_FILE:gyroarray>
                   ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(recorded_cli_hostile PROPERTIES LABELS fast COST 10)
  add_test(NAME recorded_cli_real_data
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_hostile_test.sh $<TARGET_FILE:gyroarray>
                   ${PROJECT_SOURCE_DIR}/../shared/data real)
  set_tests_properties(recorded_cli_real_data PROPERTIES LABELS fast SKIP_RETURN_CODE 77)
endif()
