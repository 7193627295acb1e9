gyroarray_module(geometry
  SOURCES sensor.cpp platform.cpp array.cpp
  PUBLIC_DEPS Eigen3::Eigen)
