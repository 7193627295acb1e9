# batch/: the batch-study framework: a study YAML (studies/*.yaml) expanded into run
# points, validated before any work, run by kind (analytic, monte_carlo,
# exhaustive_search, optimize), checkpointed and written as HDF5 + CSV (docs/studies.md).
gyroarray_module(batch
  SOURCES src/study.cpp src/run_analytic.cpp src/run_monte_carlo.cpp src/run_search.cpp
          src/run_optimize.cpp src/run_fdi.cpp src/schedule.cpp
  PUBLIC_DEPS gyroarray::io
  PRIVATE_DEPS fmt::fmt)
