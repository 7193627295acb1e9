# gyroarray_add_tests(<name> SOURCES ... DEPS ... [COST s] [SLOW_COST s]): one Catch2
# executable per module, registered twice with ctest: <name> runs every case not tagged
# [slow], <name>_slow runs the [slow] cases (label "slow"). The sanitizer build runs
# `ctest -L fast`. COST and SLOW_COST are the entries' measured seconds (fast: under the
# sanitizers; slow: Release), so that a fresh build's ctest, which has no timings of its
# own yet, starts the longest first instead of last (README, "Tests").
# Catch2's main() is compiled once (it takes as long as a large test file) and linked
# into every test executable.
add_library(gyroarray_catch_main STATIC ${PROJECT_SOURCE_DIR}/tests/support/catch_main.cpp)
target_link_libraries(gyroarray_catch_main PUBLIC Catch2::Catch2 PRIVATE gyroarray_warnings
                      gyroarray_sanitize)

# out = TRUE when one of the test sources (relative to this folder) matches `pattern`.
function(gyroarray_sources_have out pattern)
  set(found FALSE)
  foreach(src ${ARGN})
    set(text "")
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${src})
      file(READ ${CMAKE_CURRENT_SOURCE_DIR}/${src} text)
    endif()
    if(text MATCHES "${pattern}")
      set(found TRUE)
    endif()
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()

function(gyroarray_add_tests name)
  cmake_parse_arguments(T "" "COST;SLOW_COST" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  # Test files compiled four to a unit (CMake's unity build): most of a test file's
  # compilation is instantiating the same Catch2 and Eigen templates as its neighbours,
  # so grouping them cuts the test executables' compile time from 349 to 195 s of CPU
  # (228 -> 148 s on 2 cores, Release, 2026-12-24). File-local helpers therefore need
  # distinct names across the files of a test executable.
  set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
  target_link_libraries(${name} PRIVATE gyroarray_catch_main ${T_DEPS} gyroarray_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    GYROARRAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GYROARRAY_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  # Hidden cases ([.], reports that print tables for the docs) run only by name: a filter
  # made only of exclusions would otherwise select them too.
  add_test(NAME ${name} COMMAND ${name} "~[slow]~[real]~[.]" --order decl --warn NoTests)
  set_tests_properties(${name} PROPERTIES LABELS fast)
  if(T_COST)
    set_tests_properties(${name} PROPERTIES COST ${T_COST})
  endif()
  # Register the slow half only when some source has a [slow] case (so no ctest entry
  # ever runs zero test cases); --warn NoTests makes an empty match a failure.
  gyroarray_sources_have(has_slow "\\[slow\\]" ${T_SOURCES})
  if(has_slow)
    add_test(NAME ${name}_slow COMMAND ${name} "[slow]~[real]~[.]" --order decl --warn NoTests)
    set_tests_properties(${name}_slow PROPERTIES LABELS slow)
    if(T_SLOW_COST)
      set_tests_properties(${name}_slow PROPERTIES COST ${T_SLOW_COST})
    endif()
  endif()
  # The cases that read the real recording ([real]): their own entry, reported as
  # Skipped (exit 77) when ../shared/data is absent.
  gyroarray_sources_have(has_real "\\[real\\]" ${T_SOURCES})
  if(has_real)
    add_test(NAME ${name}_real_data
             COMMAND bash ${PROJECT_SOURCE_DIR}/tests/run_real_data.sh
                     ${PROJECT_SOURCE_DIR}/../shared/data $<TARGET_FILE:${name}>)
    set_tests_properties(${name}_real_data PROPERTIES LABELS fast SKIP_RETURN_CODE 77)
  endif()
endfunction()

set(GYROARRAY_TEST_MODULES geometry fdi kalman sim optim recorded io batch mpi)
foreach(module ${GYROARRAY_TEST_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# The layout rule (docs/architecture.md): the checker's self-test, then the tree.
if(Python3_EXECUTABLE)
  add_test(NAME layout_rule_self_test
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_layout.py --self-test)
  add_test(NAME layout_rule COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_layout.py)
  set_tests_properties(layout_rule_self_test layout_rule PROPERTIES LABELS fast)
endif()

# The figure scripts on real study output (label scripts: the Release suite only).
if(Python3_EXECUTABLE AND TARGET gyroarray)
  add_test(NAME plot_fdi_script
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/scripts/plot_fdi_test.sh $<TARGET_FILE:gyroarray>
                   ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/plot_fdi)
  set_tests_properties(plot_fdi_script PROPERTIES LABELS scripts TIMEOUT 120 COST 7)
  add_test(NAME plot_study_script
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/scripts/plot_study_test.sh $<TARGET_FILE:gyroarray>
                   ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/plot_study)
  set_tests_properties(plot_study_script PROPERTIES LABELS scripts TIMEOUT 120 COST 18)
endif()
# The NumPy peer of the whole-command benchmark (scripts/numpy_pipeline.py), both walks.
if(Python3_EXECUTABLE)
  add_test(NAME numpy_peer_script COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/scripts/numpy_peer_test.py)
  set_tests_properties(numpy_peer_script PROPERTIES LABELS scripts TIMEOUT 120 COST 2)
endif()

# A downstream project builds against the installed package (examples/downstream).
if(GYROARRAY_INSTALL AND TARGET gyroarray)
  add_test(NAME downstream_install
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/downstream_test.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/downstream)
  set_tests_properties(downstream_install PROPERTIES LABELS install TIMEOUT 600 COST 11)
endif()

# One HDF5 per process: executables link the static archives (GYROARRAY_HDF5_STATIC), and
# none may load libhdf5.so as well (the two copies' global state would mix; it crashed a
# clang build of io_tests that linked HDF5::HDF5 beside gyroarray::io).
if(GYROARRAY_HDF5_LINKS_STATIC AND TARGET gyroarray AND TARGET io_tests AND TARGET recorded_tests)
  add_test(NAME hdf5_linked_once
           COMMAND bash -c "for exe in \"$@\"; do readelf -d \"$exe\" | grep -F libhdf5 && { echo \"$exe needs libhdf5.so\"; exit 1; }; done; exit 0"
                   hdf5_linked_once $<TARGET_FILE:gyroarray> $<TARGET_FILE:io_tests> $<TARGET_FILE:recorded_tests>)
  set_tests_properties(hdf5_linked_once PROPERTIES LABELS fast)
endif()

# Command-line cases: exit codes and messages in the user's words (tests/cli/cli_cases.sh).
if(TARGET gyroarray)
  add_test(NAME cli_cases COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cli/cli_cases.sh $<TARGET_FILE:gyroarray>
                                  ${CMAKE_CURRENT_BINARY_DIR}/cli_cases ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_cases PROPERTIES LABELS fast TIMEOUT 300 COST 14)
endif()

# The Python module against the command line (pytest, python/tests).
if(TARGET gyroarray_python AND TARGET gyroarray AND Python3_EXECUTABLE)
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(python_tests PROPERTIES LABELS fast TIMEOUT 600
    ENVIRONMENT "GYROARRAY_PYTHON_MODULE_DIR=${PROJECT_BINARY_DIR}/python;GYROARRAY_BIN=$<TARGET_FILE:gyroarray>;GYROARRAY_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
