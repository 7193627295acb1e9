# Every dependency is a Debian 12 package. A missing one stops configure with the
# package name to install (scripts/setup.sh installs all of them).

macro(gyroarray_require found_var what package)
  if(NOT ${found_var})
    message(FATAL_ERROR
      "gyroarray: ${what} not found. Install the Debian package: "
      "sudo apt-get install ${package}   (or run: bash scripts/setup.sh deps)")
  endif()
endmacro()

find_package(Eigen3 3.4 QUIET NO_MODULE)
gyroarray_require(Eigen3_FOUND "Eigen 3.4" libeigen3-dev)

find_package(NLopt QUIET CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/nlopt_cxx)
if(NLopt_FOUND AND NOT TARGET NLopt::nlopt_cxx AND TARGET NLopt::nlopt)
  add_library(NLopt::nlopt_cxx ALIAS NLopt::nlopt)
endif()
find_path(NLOPT_HPP_DIR nlopt.hpp)
if(NOT NLOPT_HPP_DIR)
  set(NLopt_FOUND FALSE)
endif()
gyroarray_require(NLopt_FOUND "NLopt (C++ API, nlopt.hpp)" libnlopt-cxx-dev)

find_package(OpenMP QUIET COMPONENTS CXX)
gyroarray_require(OpenMP_CXX_FOUND "OpenMP for C++" "g++ (libgomp1)")

find_package(HDF5 QUIET COMPONENTS C CXX)
gyroarray_require(HDF5_FOUND "HDF5 with its C++ API" libhdf5-dev)

# Executables link Debian's static HDF5 archives (libhdf5-dev ships them next to the
# shared ones). Debian's libhdf5.so needs libcurl (for the S3 driver, unused here) and
# with it about 35 more shared libraries; loading them cost 7.5 ms of every command's
# start (19 ms -> 11.5 ms for `gyroarray --version` on the 2-core VM, docs/recorded.md
# section 9). The static archive brings only the objects used, none of them curl's.
# Shared objects (the Python module) keep libhdf5.so: the archives are not built -fPIC.
# gyroarray_hdf5 picks per consuming target: $<TARGET_PROPERTY:TYPE> in a link interface
# is the type of the target being linked. Everything that calls HDF5 links gyroarray_hdf5,
# never HDF5::HDF5, so that no process holds both copies.
option(GYROARRAY_HDF5_STATIC "Link executables with the static HDF5 archives" ON)
add_library(gyroarray_hdf5 INTERFACE)
set(_gyroarray_hdf5_link HDF5::HDF5)
if(GYROARRAY_HDF5_STATIC)
  get_filename_component(_hdf5_dir "${HDF5_C_LIBRARY_hdf5}" DIRECTORY)
  find_library(GYROARRAY_HDF5_C_ARCHIVE NAMES libhdf5.a libhdf5_serial.a
               HINTS "${_hdf5_dir}" NO_DEFAULT_PATH)
  find_library(GYROARRAY_HDF5_CXX_ARCHIVE NAMES libhdf5_cpp.a libhdf5_serial_cpp.a
               HINTS "${_hdf5_dir}" NO_DEFAULT_PATH)
  find_library(GYROARRAY_SZIP_LIBRARY NAMES sz)
  find_package(ZLIB QUIET)
  if(GYROARRAY_HDF5_C_ARCHIVE AND GYROARRAY_HDF5_CXX_ARCHIVE AND GYROARRAY_SZIP_LIBRARY
     AND ZLIB_FOUND)
    set(_gyroarray_hdf5_static ${GYROARRAY_HDF5_CXX_ARCHIVE} ${GYROARRAY_HDF5_C_ARCHIVE}
        ${GYROARRAY_SZIP_LIBRARY} ZLIB::ZLIB ${CMAKE_DL_LIBS} m)
    set(_gyroarray_hdf5_link
        "$<IF:$<STREQUAL:$<TARGET_PROPERTY:TYPE>,EXECUTABLE>,${_gyroarray_hdf5_static},HDF5::HDF5>")
    target_include_directories(gyroarray_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
    target_compile_definitions(gyroarray_hdf5 INTERFACE ${HDF5_DEFINITIONS})
    set(GYROARRAY_HDF5_LINKS_STATIC TRUE)  # tests/CMakeLists.txt checks it holds
  else()
    message(STATUS "gyroarray: HDF5's static archives (or libsz, zlib) not found: "
                   "executables link libhdf5.so")
  endif()
endif()
target_link_libraries(gyroarray_hdf5 INTERFACE ${_gyroarray_hdf5_link})

find_package(yaml-cpp QUIET)
gyroarray_require(yaml-cpp_FOUND "yaml-cpp" libyaml-cpp-dev)

find_path(RANDOM123_INCLUDE_DIR Random123/philox.h)
gyroarray_require(RANDOM123_INCLUDE_DIR "Random123 (Random123/philox.h)" librandom123-dev)
if(NOT TARGET gyroarray_random123)
  # Header-only and used only inside sim's sources: linked as $<BUILD_INTERFACE:...>.
  add_library(gyroarray_random123 INTERFACE)
  target_include_directories(gyroarray_random123 SYSTEM INTERFACE ${RANDOM123_INCLUDE_DIR})
endif()

if(GYROARRAY_BUILD_CLI)
  find_package(CLI11 QUIET CONFIG)
  gyroarray_require(CLI11_FOUND "CLI11" libcli11-dev)
endif()

find_package(nlohmann_json 3 QUIET)
gyroarray_require(nlohmann_json_FOUND "nlohmann-json" nlohmann-json3-dev)

find_package(fmt QUIET)
gyroarray_require(fmt_FOUND "fmt" libfmt-dev)

if(GYROARRAY_BUILD_TESTS)
  find_package(Catch2 2 QUIET)
  gyroarray_require(Catch2_FOUND "Catch2 2.x" catch2)
endif()
if(GYROARRAY_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  gyroarray_require(benchmark_FOUND "Google Benchmark" libbenchmark-dev)
endif()

# MPI (optional, docs/mpi.md): `mpirun -np P gyroarray run STUDY.yaml` spreads a study
# over P ranks. On by default when found (Debian: libopenmpi-dev openmpi-bin);
# -DGYROARRAY_MPI=OFF builds without it.
set(MPI_CXX_SKIP_MPICXX TRUE)  # the C API only; no deprecated C++ bindings
find_package(MPI QUIET COMPONENTS CXX)
option(GYROARRAY_MPI "Build the MPI executor for 'gyroarray run' (needs MPI)" ${MPI_CXX_FOUND})
if(GYROARRAY_MPI)
  gyroarray_require(MPI_CXX_FOUND "MPI for C++ (or configure with -DGYROARRAY_MPI=OFF)"
                    "libopenmpi-dev openmpi-bin")
endif()

# Python 3 for the plotting scripts (and the Python module): scripts/setup.sh passes
# -DPython3_EXECUTABLE=/usr/bin/python3, Debian's interpreter with numpy and matplotlib.
find_package(Python3 QUIET COMPONENTS Interpreter Development.Module)
