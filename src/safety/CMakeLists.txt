ctracc_module(safety
  SOURCES fault.cpp guard_limits.cpp guard.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)
