add_executable(optim_bench optim_bench.cpp)
target_link_libraries(optim_bench PRIVATE benchmark::benchmark gyroarray::optim gyroarray_warnings)
