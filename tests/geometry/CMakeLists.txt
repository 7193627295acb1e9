gyroarray_add_tests(geometry_tests SOURCES sensor_test.cpp platform_test.cpp array_test.cpp DEPS gyroarray::geometry)
