# Warnings apply to gyroarray's own targets only (linked PRIVATE), never to dependencies.
add_library(gyroarray_warnings INTERFACE)
target_compile_options(gyroarray_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual)
if(GYROARRAY_WERROR)
  target_compile_options(gyroarray_warnings INTERFACE -Werror)
endif()
if(GYROARRAY_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false maybe-uninitialized warnings inside libstdc++ (std::regex,
  # std::function) when ASan instrumentation is on; the Release build keeps the check.
  target_compile_options(gyroarray_warnings INTERFACE -Wno-maybe-uninitialized)
endif()

add_library(gyroarray_sanitize INTERFACE)
if(GYROARRAY_SANITIZE)
  target_compile_options(gyroarray_sanitize INTERFACE -fsanitize=address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(gyroarray_sanitize INTERFACE -fsanitize=address,undefined)
endif()

# gyroarray_module(<name> SOURCES ... DEPS ...): one library per module, included from
# the repository root ("geometry/array.hpp"), alias gyroarray::<name>.
function(gyroarray_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(gyroarray_${name} STATIC ${M_SOURCES})
  add_library(gyroarray::${name} ALIAS gyroarray_${name})
  target_include_directories(gyroarray_${name} PUBLIC ${PROJECT_SOURCE_DIR}
                             ${PROJECT_BINARY_DIR}/generated)
  target_compile_features(gyroarray_${name} PUBLIC cxx_std_17)
  target_link_libraries(gyroarray_${name} PUBLIC ${M_PUBLIC_DEPS} gyroarray_sanitize
                        PRIVATE ${M_PRIVATE_DEPS} gyroarray_warnings)
endfunction()
