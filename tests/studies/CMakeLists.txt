gyroarray_add_tests(studies_tests SOURCES yaml_util_test.cpp array_spec_test.cpp study_test.cpp shipped_studies_test.cpp
                    DEPS gyroarray::studies)

# A study killed with SIGKILL mid-run (and mid-write) recovers bit for bit on resume.
add_test(NAME studies_sigkill_resume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_test.sh $<TARGET_FILE:gyroarray>
                 $<TARGET_FILE:gyroarray_compare_results> ${CMAKE_CURRENT_SOURCE_DIR}/kill_study.yaml
                 ${CMAKE_CURRENT_BINARY_DIR}/kill_out)
set_tests_properties(studies_sigkill_resume PROPERTIES LABELS slow TIMEOUT 300)
