cmake_minimum_required(VERSION 3.18)
project(gyroarray VERSION 0.1.0 LANGUAGES C CXX)

# gyroarray: design and simulation of redundant arrays of MEMS rate gyros.
# Modules (one library target each): geometry -> sim, optim -> studies -> gyroarray CLI.

option(GYROARRAY_WERROR "Treat compiler warnings as errors (CI sets this)" OFF)
option(GYROARRAY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GYROARRAY_BUILD_TESTS "Build the Catch2 test suite" ON)
option(GYROARRAY_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GyroarrayDependencies)
include(GyroarrayWarnings)

# Version and git revision, baked into the binary (studies write them into results).
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                OUTPUT_VARIABLE GYROARRAY_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT GYROARRAY_GIT_REVISION)
  set(GYROARRAY_GIT_REVISION "unknown")
endif()
configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/gyroarray/version.hpp @ONLY)

add_subdirectory(geometry)
add_subdirectory(sim)
add_subdirectory(optim)
add_subdirectory(studies)
if(GYROARRAY_MPI)
  add_subdirectory(studies/mpi)
endif()

if(GYROARRAY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(tests/mpi)  # split/serialization tests; the mpirun tests need GYROARRAY_MPI
endif()
if(GYROARRAY_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
