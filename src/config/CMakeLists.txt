# YAML is parsed here only (docs/ARCHITECTURE.md: no YAML::Node beyond config/).
ctracc_module(config
  SOURCES
    config_error.cpp
    config_loader.cpp
    controller_section.cpp
    damping_stability.cpp
    hal_section.cpp
    motion_section.cpp
    teach_section.cpp
    reference_limit_check.cpp
    safety_section.cpp
    socketcan_section.cpp
    trajectory_section.cpp
    value_text.cpp
    yaml_document.cpp
    yaml_reader.cpp
    yaml_text_limits.cpp
  PUBLIC_DEPS ctracc::control ctracc::model ctracc::safety ctracc::sim ctracc::traj ctracc::hal
  PRIVATE_DEPS ctracc::telemetry yaml-cpp fmt::fmt)
