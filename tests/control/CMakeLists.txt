ctracc_add_test(test_control_riccati
  SOURCES riccati_test.cpp lyapunov_test.cpp
  LIBS ctracc::control
  LABELS unit)

ctracc_add_test(test_control_fuzzy
  SOURCES fuzzy_basis_test.cpp adaptive_fuzzy_bound_test.cpp
  LIBS ctracc::control
  LABELS unit)

ctracc_add_test(test_control_sign
  SOURCES sign_test.cpp
  LIBS ctracc::control ctracc::model
  LABELS unit)

ctracc_add_test(test_control_ctracc
  SOURCES ctracc_test.cpp
  LIBS ctracc::control ctracc::model
  LABELS unit)

ctracc_add_test(test_control_teach_torque
  SOURCES teach_torque_test.cpp
  LIBS ctracc::control
  LABELS unit)

# What gives Θ its meaning (the fingerprint) and Θ of all rule bases at once.
ctracc_add_test(test_control_theta
  SOURCES controller_fingerprint_test.cpp controller_theta_test.cpp
  LIBS ctracc::control ctracc::model fmt::fmt
  LABELS unit)
