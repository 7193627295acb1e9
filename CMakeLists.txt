cmake_minimum_required(VERSION 3.18)
project(gyroarray VERSION 0.2.0 LANGUAGES C CXX
        DESCRIPTION "Design and simulation of redundant arrays of MEMS rate gyros")

# Module libraries follow the data flow (docs/architecture.md):
#   core -> geometry, fdi, kalman -> sim, optim -> recorded -> io -> batch -> mpi -> cli
# Each is one target gyroarray::<module>; public headers are <gyroarray/<module>/...>.

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(GYROARRAY_TOP_LEVEL ON)
else()
  set(GYROARRAY_TOP_LEVEL OFF)
endif()

option(GYROARRAY_WERROR "Treat compiler warnings as errors (CI sets this)" OFF)
option(GYROARRAY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GYROARRAY_BUILD_TESTS "Build the test suite" ${GYROARRAY_TOP_LEVEL})
option(GYROARRAY_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${GYROARRAY_TOP_LEVEL})
option(GYROARRAY_BUILD_CLI "Build the gyroarray command line" ON)
option(GYROARRAY_INSTALL "Generate install rules and the package config" ${GYROARRAY_TOP_LEVEL})
option(GYROARRAY_FUZZ "Build the libFuzzer targets in fuzz/ (clang: CC=clang-14 CXX=clang++-14)" OFF)

if(GYROARRAY_TOP_LEVEL)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type")
  endif()
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  # One folder for the executables, beside share/gyroarray/ (the same layout as an
  # installed tree, so the command line finds its scripts the same way in both).
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GyroarrayDependencies)
include(GyroarrayWarnings)
include(GyroarrayModule)

if(GYROARRAY_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "GYROARRAY_FUZZ needs clang (libFuzzer): CC=clang-14 CXX=clang++-14 cmake ...")
  endif()
  # Everything is checked by ASan + UBSan. The modules the fuzz targets explore (the
  # parsers, readers and loaders: GYROARRAY_FUZZ_COVERAGE_MODULES, and the command line)
  # also get libFuzzer's coverage hooks; the numerical modules do not (their hooks would
  # double the sanitizer test run of the same build, and no input steers them). The fuzz
  # targets link libFuzzer (fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  set(GYROARRAY_FUZZ_COVERAGE_MODULES core io recorded batch)
endif()

add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(fdi)
add_subdirectory(kalman)
add_subdirectory(sim)
add_subdirectory(optim)
add_subdirectory(recorded)
add_subdirectory(io)
add_subdirectory(batch)
if(GYROARRAY_MPI)
  add_subdirectory(mpi)
endif()
if(GYROARRAY_BUILD_CLI)
  add_subdirectory(cli)
endif()
option(GYROARRAY_BUILD_PYTHON "Build the gyroarray Python module (pybind11)" ${GYROARRAY_TOP_LEVEL})
if(GYROARRAY_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(GYROARRAY_FUZZ)
  add_subdirectory(fuzz)
endif()

if(GYROARRAY_INSTALL)
  include(GyroarrayInstall)
endif()

if(GYROARRAY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GYROARRAY_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
