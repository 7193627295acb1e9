# optim/: objectives on H^T R^-1 H, exact exhaustive search over platform sites, and
# continuous NLopt optimisation of free geometries (issue 4, docs/optim.md).
gyroarray_module(optim
  SOURCES objective.cpp search.cpp continuous.cpp
  PUBLIC_DEPS gyroarray::geometry NLopt::nlopt_cxx OpenMP::OpenMP_CXX)
