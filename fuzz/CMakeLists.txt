# fuzz/: libFuzzer targets (issue 16, fuzz/README.md). Configured with
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build/fuzz -DGYROARRAY_FUZZ=ON
# (the top-level CMakeLists instruments every gyroarray library with
# -fsanitize=fuzzer-no-link,address,undefined when GYROARRAY_FUZZ is on). Run them with
# fuzz/run_fuzz.sh: a short fixed budget per target plus the whole corpus as regression.
set(GYROARRAY_FUZZ_TARGETS fuzz_text_import fuzz_table_import fuzz_study_load)
set(fuzz_text_import_deps gyroarray::io gyroarray::recorded)
set(fuzz_table_import_deps gyroarray::io)
set(fuzz_study_load_deps gyroarray::batch)
if(TARGET gyroarray_cli_commands)  # the command line's parsers (GYROARRAY_BUILD_CLI)
  list(APPEND GYROARRAY_FUZZ_TARGETS fuzz_cli)
  set(fuzz_cli_deps gyroarray_cli_commands)
endif()
foreach(target ${GYROARRAY_FUZZ_TARGETS})
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE ${${target}_deps} gyroarray_warnings)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
add_custom_target(fuzz_targets DEPENDS ${GYROARRAY_FUZZ_TARGETS})
