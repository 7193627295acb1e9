# optim/: objectives on H^T R^-1 H, exact exhaustive search over platform sites, and
# continuous NLopt optimisation of free geometries (docs/optim.md).
gyroarray_module(optim
  SOURCES src/objective.cpp src/continuous.cpp src/search.cpp src/search_problem.cpp
          src/search_symmetry.cpp src/search_kernel.cpp src/search_stats.cpp src/search_partial.cpp
  PUBLIC_DEPS gyroarray::geometry
  PRIVATE_DEPS gyroarray::fdi NLopt::nlopt_cxx OpenMP::OpenMP_CXX)
