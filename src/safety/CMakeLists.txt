ctracc_module(safety
  SOURCES fault.cpp guard_limits.cpp guard.cpp
  PUBLIC_DEPS ctracc::common Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)
