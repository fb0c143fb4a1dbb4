# ctracc_telemetry: tick record layout, CSV log writer thread and reader, eq. (24) metrics
# (docs/ARCHITECTURE.md, "Modules").
ctracc_module(telemetry
  SOURCES
    csv_log_file.cpp
    log_rotation.cpp
    log_writer.cpp
    regular_file.cpp
    telemetry_csv_reader.cpp
    telemetry_log.cpp
    tick_record_layout.cpp
    tracking_metrics.cpp
  PUBLIC_DEPS ctracc::rt Eigen3::Eigen Threads::Threads
  PRIVATE_DEPS ctracc::common fmt::fmt spdlog::spdlog)
