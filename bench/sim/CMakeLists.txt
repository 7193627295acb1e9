add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE benchmark::benchmark gyroarray::sim gyroarray_warnings)
