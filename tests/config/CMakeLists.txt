ctracc_add_test(test_config_loader
  SOURCES config_loader_test.cpp yaml_limits_test.cpp start_checks_test.cpp config_values_test.cpp
          damping_stability_test.cpp
  LIBS ctracc::config yaml-cpp LABELS unit)
# The nesting scan (yaml_text_limits.hpp) is private to the module; its test reaches it here.
target_include_directories(test_config_loader PRIVATE ${PROJECT_SOURCE_DIR}/src/config)
ctracc_add_test(test_config_mutations SOURCES config_mutation_test.cpp
  LIBS ctracc::config LABELS unit TIMEOUT 600)
