# studies/mpi/: the MPI executor of `gyroarray run` (docs/mpi.md). Built only with
# GYROARRAY_MPI; the MPI headers come in as SYSTEM includes through MPI::MPI_CXX.
gyroarray_module(mpi
  SOURCES mpi_runner.cpp run_output_wire.cpp
  PUBLIC_DEPS gyroarray::studies
  PRIVATE_DEPS MPI::MPI_CXX)
