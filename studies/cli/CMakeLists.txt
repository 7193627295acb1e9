add_executable(gyroarray main.cpp cli_util.cpp cmd_geometry.cpp cmd_simulate.cpp cmd_allan.cpp
               cmd_search.cpp cmd_optimize.cpp cmd_recorded.cpp)
target_link_libraries(gyroarray PRIVATE gyroarray::studies gyroarray::recorded CLI11::CLI11 gyroarray_warnings)
