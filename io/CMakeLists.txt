# io/: every file format: the YAML schemas (arrays, simulations, searches, studies'
# array sections), recorded-data readers (text, Razor, MATLAB v7.3, HDF5), the results
# tree and its HDF5/CSV forms, JSON and table reports, atomic writers.
gyroarray_module(io
  SOURCES src/yaml.cpp src/array_yaml.cpp src/study_array.cpp src/simulation.cpp
          src/text_columns.cpp src/search_spec.cpp src/results.cpp src/report.cpp src/import.cpp
          src/text_import.cpp src/hdf5_import.cpp src/npy_import.cpp
          src/recorded_files.cpp src/fusion_report.cpp src/raw_output.cpp src/fdi_report.cpp
  PUBLIC_DEPS gyroarray::recorded gyroarray::optim gyroarray::sim yaml-cpp
              nlohmann_json::nlohmann_json
  PRIVATE_DEPS $<BUILD_INTERFACE:gyroarray_hdf5> $<INSTALL_INTERFACE:HDF5::HDF5> fmt::fmt OpenMP::OpenMP_CXX)
