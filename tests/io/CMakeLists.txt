gyroarray_add_tests(io_tests SOURCES yaml_test.cpp array_yaml_test.cpp import_test.cpp
                    recorded_files_test.cpp raw_output_test.cpp
                    DEPS gyroarray::io gyroarray_hdf5 fmt::fmt COST 11)
