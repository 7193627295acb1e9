# tests/mpi/: the split hooks and exact serialization (always; label fast), and, with
# GYROARRAY_MPI, `gyroarray run` under mpirun for P = 1, 2, 3 compared bit for bit with a
# plain run, plus fault, stalled-rank (SIGSTOP), signal and resume tests (label mpi;
# docs/mpi.md). mpi_test.sh exits 77 (skipped) when the launcher is missing.
gyroarray_add_tests(split_tests SOURCES split_test.cpp DEPS gyroarray::batch)

# Bit-for-bit comparison of two study results (also used by tests/studies/kill_test.sh).
add_executable(gyroarray_compare_results compare_results.cpp)
target_link_libraries(gyroarray_compare_results PRIVATE gyroarray::batch gyroarray_warnings)
target_include_directories(gyroarray_compare_results PRIVATE ${PROJECT_SOURCE_DIR}/tests)

if(GYROARRAY_MPI)
  # Always allow oversubscription and root (CI: 2 cores, root; OpenMPI 4.1).
  set(GYROARRAY_MPIEXEC_ARGS --oversubscribe --allow-run-as-root)
  if(MPIEXEC_PREFLAGS)
    list(APPEND GYROARRAY_MPIEXEC_ARGS ${MPIEXEC_PREFLAGS})
  endif()
  set(driver ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.sh)
  string(JOIN " " mpiexec_args ${GYROARRAY_MPIEXEC_ARGS})
  set(common ${MPIEXEC_EXECUTABLE} "${mpiexec_args}" $<TARGET_FILE:gyroarray>
             $<TARGET_FILE:gyroarray_compare_results> ${CMAKE_CURRENT_SOURCE_DIR}/mpi_study.yaml
             ${CMAKE_CURRENT_BINARY_DIR}/out)
  add_test(NAME mpi_reference COMMAND bash ${driver} reference ${common})
  set_tests_properties(mpi_reference PROPERTIES LABELS mpi FIXTURES_SETUP mpi_reference TIMEOUT 60)
  foreach(np 1 2 3)
    add_test(NAME mpi_identical_np${np} COMMAND bash ${driver} identical ${common} ${np})
    set_tests_properties(mpi_identical_np${np} PROPERTIES LABELS mpi FIXTURES_REQUIRED mpi_reference
                         TIMEOUT 60 RESOURCE_LOCK mpi_cores)
  endforeach()
  add_test(NAME mpi_fault_and_resume COMMAND bash ${driver} fault ${common} 2)
  set_tests_properties(mpi_fault_and_resume PROPERTIES LABELS mpi FIXTURES_REQUIRED mpi_reference
                       TIMEOUT 60 RESOURCE_LOCK mpi_cores)
  # A rank stopped (SIGSTOP) and signals (SIGTERM, SIGINT) in the middle of a longer study.
  set(stall ${MPIEXEC_EXECUTABLE} "${mpiexec_args}" $<TARGET_FILE:gyroarray>
            $<TARGET_FILE:gyroarray_compare_results> ${CMAKE_CURRENT_SOURCE_DIR}/stall_study.yaml
            ${CMAKE_CURRENT_BINARY_DIR}/out_stall)
  add_test(NAME mpi_stall_reference COMMAND bash ${driver} reference ${stall})
  set_tests_properties(mpi_stall_reference PROPERTIES LABELS mpi FIXTURES_SETUP mpi_stall_reference
                       TIMEOUT 60 RESOURCE_LOCK mpi_cores)
  foreach(mode stall signal)
    add_test(NAME mpi_${mode} COMMAND bash ${driver} ${mode} ${stall})
    set_tests_properties(mpi_${mode} PROPERTIES LABELS mpi FIXTURES_REQUIRED mpi_stall_reference
                         TIMEOUT 120 RESOURCE_LOCK mpi_cores COST 16)
  endforeach()
  set_tests_properties(mpi_reference mpi_identical_np1 mpi_identical_np2 mpi_identical_np3
                       mpi_fault_and_resume mpi_stall_reference mpi_stall mpi_signal
                       PROPERTIES SKIP_RETURN_CODE 77)
endif()
