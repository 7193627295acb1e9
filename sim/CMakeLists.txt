# sim/: Monte-Carlo noise simulator, bias handling, fusion, statistics, Allan variance.
gyroarray_module(sim
  SOURCES random.cpp moments.cpp error_model.cpp bias_removal.cpp monte_carlo.cpp allan.cpp
          serialize.cpp
  PUBLIC_DEPS gyroarray::geometry OpenMP::OpenMP_CXX gyroarray_random123)
# Bit-identical results on every code path (vectorised clones included): no FMA
# contraction, so a*b+c is always rounded twice; no errno from sqrt (lets loops vectorise).
target_compile_options(gyroarray_sim PRIVATE -ffp-contract=off -fno-math-errno)
