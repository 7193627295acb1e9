# cli/: the gyroarray command line. Thin: parse the options, call one library function,
# format the result. The commands are a static library (gyroarray_cli_commands: the
# executable and the command-line fuzz target share it); main.cpp parses and runs.
add_library(gyroarray_cli_commands STATIC app.cpp cli_util.cpp cmd_run.cpp cmd_geometry.cpp
            cmd_simulate.cpp cmd_allan.cpp cmd_search.cpp cmd_optimize.cpp cmd_recorded.cpp
            recorded_args.cpp sim_flags.cpp cmd_fdi.cpp objective_flags.cpp)
target_include_directories(gyroarray_cli_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gyroarray_cli_commands PUBLIC gyroarray::batch CLI11::CLI11 fmt::fmt
                      PRIVATE OpenMP::OpenMP_CXX gyroarray_warnings gyroarray_sanitize)
if(GYROARRAY_MPI)
  target_link_libraries(gyroarray_cli_commands PRIVATE gyroarray::mpi)
  target_compile_definitions(gyroarray_cli_commands PRIVATE GYROARRAY_WITH_MPI)
endif()
# The interpreter for the plotting scripts (--plot): the one found here, or
# $GYROARRAY_PYTHON at run time.
target_compile_definitions(gyroarray_cli_commands PRIVATE GYROARRAY_PYTHON="${Python3_EXECUTABLE}")
if(GYROARRAY_FUZZ)  # explored by fuzz/fuzz_cli.cpp
  target_compile_options(gyroarray_cli_commands PRIVATE -fsanitize=fuzzer-no-link)
endif()

add_executable(gyroarray main.cpp)
target_link_libraries(gyroarray PRIVATE gyroarray_cli_commands gyroarray_warnings gyroarray_sanitize)
# Scripts beside the binary, as in an installed tree: <bin>/../share/gyroarray/scripts.
add_custom_command(TARGET gyroarray POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E make_directory $<TARGET_FILE_DIR:gyroarray>/../share/gyroarray
  COMMAND ${CMAKE_COMMAND} -E create_symlink ${PROJECT_SOURCE_DIR}/scripts
          $<TARGET_FILE_DIR:gyroarray>/../share/gyroarray/scripts
  VERBATIM)
