# sim/: Monte-Carlo noise simulator (issue 3). Sources are added as they land.
add_library(gyroarray_sim INTERFACE)
add_library(gyroarray::sim ALIAS gyroarray_sim)
target_link_libraries(gyroarray_sim INTERFACE gyroarray::geometry)
