# optim/: exhaustive search and NLopt optimisation (issue 4). Sources are added as they land.
add_library(gyroarray_optim INTERFACE)
add_library(gyroarray::optim ALIAS gyroarray_optim)
target_link_libraries(gyroarray_optim INTERFACE gyroarray::geometry)
