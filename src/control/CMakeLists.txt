# ctracc_control: the CTRACC law and its parts (docs/ARCHITECTURE.md, "Modules")
ctracc_module(control
  SOURCES
    adaptive_fuzzy_bound.cpp
    care.cpp
    controller_fingerprint.cpp
    controller_theta.cpp
    ctracc.cpp
    fuzzy_basis.cpp
    lyapunov.cpp
    riccati.cpp
    rule_base_layout.cpp
    teach_torque.cpp
  PUBLIC_DEPS ctracc::model Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)

# The per-tick hot path (Ctracc::update and the rule bases): at -O3 gcc vectorises the plain
# loops over Θ and the basis (-O2's very-cheap cost model leaves them scalar). See
# bench/control/ctracc_bench.cpp.
ctracc_hot_path_sources(ctracc_control ctracc.cpp fuzzy_basis.cpp adaptive_fuzzy_bound.cpp)
