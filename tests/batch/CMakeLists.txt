gyroarray_add_tests(batch_tests SOURCES study_test.cpp schema_test.cpp shipped_studies_test.cpp fdi_test.cpp
                    kalman_studies_test.cpp schedule_test.cpp
                    DEPS gyroarray::batch COST 105)

# A study killed with SIGKILL mid-run (and mid-write) recovers bit for bit on resume.
add_test(NAME batch_sigkill_resume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_test.sh $<TARGET_FILE:gyroarray>
                 $<TARGET_FILE:gyroarray_compare_results> ${CMAKE_CURRENT_SOURCE_DIR}/kill_study.yaml
                 ${CMAKE_CURRENT_BINARY_DIR}/kill_out)
set_tests_properties(batch_sigkill_resume PROPERTIES LABELS slow TIMEOUT 300 COST 10)
