gyroarray_add_tests(studies_tests SOURCES yaml_util_test.cpp array_spec_test.cpp study_test.cpp shipped_studies_test.cpp
                    DEPS gyroarray::studies)
