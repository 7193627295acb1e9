# studies/recorded/: import, checking, synchronisation, characterisation, selection and
# fusion of recorded gyro data (issue 6). File I/O lives here (it is the import layer); it
# never prints. gyroarray::studies gives the checked YAML reader (known-bias files).
gyroarray_module(recorded
  SOURCES recording.cpp import.cpp check.cpp sync.cpp characterize.cpp fuse.cpp detail/findings.cpp
          detail/h5_write.cpp
  PUBLIC_DEPS gyroarray::geometry gyroarray::sim gyroarray::optim gyroarray_hdf5
  PRIVATE_DEPS fmt::fmt gyroarray::studies)
