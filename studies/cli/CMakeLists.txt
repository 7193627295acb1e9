add_executable(gyroarray main.cpp cli_util.cpp cmd_run.cpp cmd_geometry.cpp cmd_simulate.cpp cmd_allan.cpp
               cmd_search.cpp cmd_optimize.cpp cmd_recorded.cpp)
target_link_libraries(gyroarray PRIVATE gyroarray::studies gyroarray::recorded CLI11::CLI11 gyroarray_warnings)
target_compile_definitions(gyroarray PRIVATE GYROARRAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(GYROARRAY_MPI)
  target_link_libraries(gyroarray PRIVATE gyroarray::mpi)
  target_compile_definitions(gyroarray PRIVATE GYROARRAY_WITH_MPI)
endif()
