# studies/: YAML, JSON, HDF5 and CSV input/output, study runner, and the command line.
gyroarray_module(studies
  SOURCES yaml_util.cpp array_spec.cpp report.cpp results.cpp study.cpp study_array.cpp csv_column.cpp sim_config.cpp
          run_analytic.cpp run_monte_carlo.cpp run_search.cpp run_optimize.cpp
  PUBLIC_DEPS gyroarray::geometry gyroarray::sim gyroarray::optim yaml-cpp
              nlohmann_json::nlohmann_json fmt::fmt gyroarray_hdf5)
add_subdirectory(recorded)
add_subdirectory(cli)
