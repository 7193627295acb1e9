# studies/recorded/: import, checking, synchronisation and characterisation of recorded
# gyro data (issue 6). Placeholder until its sources land.
add_library(gyroarray_recorded INTERFACE)
add_library(gyroarray::recorded ALIAS gyroarray_recorded)
