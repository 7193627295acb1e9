# gyroarray_module(<name> SOURCES ... PUBLIC_DEPS ... PRIVATE_DEPS ...)
#
# One library per module folder <name>/: public headers in <name>/include/gyroarray/<name>/
# (included as <gyroarray/<name>/x.hpp> here and by downstream projects), sources and
# private headers in <name>/src/. Target gyroarray_<name>, alias gyroarray::<name>,
# exported as gyroarray::<name>. PUBLIC_DEPS are the dependencies a public header needs;
# everything else is PRIVATE. Which module may depend on which is written down in
# docs/architecture.md and checked by scripts/check_layout.py (ctest: layout_rule).
set(GYROARRAY_MODULES "" CACHE INTERNAL "gyroarray library modules, in dependency order")

function(gyroarray_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target gyroarray_${name})
  add_library(${target} ${M_SOURCES})
  add_library(gyroarray::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME gyroarray_${name}
                        POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_link_libraries(${target}
    PUBLIC ${M_PUBLIC_DEPS} $<BUILD_INTERFACE:gyroarray_sanitize>
    PRIVATE ${M_PRIVATE_DEPS} $<BUILD_INTERFACE:gyroarray_warnings>)
  if(GYROARRAY_FUZZ AND name IN_LIST GYROARRAY_FUZZ_COVERAGE_MODULES)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
  set(GYROARRAY_MODULES ${GYROARRAY_MODULES} ${name} CACHE INTERNAL "")
endfunction()
