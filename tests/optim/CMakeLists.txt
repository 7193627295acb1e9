gyroarray_add_tests(optim_tests
  SOURCES combinatorics_test.cpp objective_test.cpp search_test.cpp continuous_test.cpp
          isolability_test.cpp
  DEPS gyroarray::optim gyroarray::fdi NLopt::nlopt_cxx COST 66 SLOW_COST 21)

# The search and optimize commands as a user meets them (exit codes, messages, renames).
if(TARGET gyroarray)
  add_test(NAME optim_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh
           $<TARGET_FILE:gyroarray> ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
  set_tests_properties(optim_cli PROPERTIES LABELS fast TIMEOUT 120 COST 19)
endif()
