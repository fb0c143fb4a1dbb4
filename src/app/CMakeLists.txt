# The executables are thin mains over a library each, by executable family, so that tests reach
# the logic and each program links only what it runs (docs/ARCHITECTURE.md, "Modules"). One
# module, app (include/ctracc/app/), in five libraries:
#   ctracc::app         what two or more families share: the tick (ControlCycle and the state
#                       machine it steps), the simulated robot and the reference it tracks, the
#                       control-socket protocol, signals, sd_notify, option and value parsing,
#                       the build's version, guarded_main (every main's body);
#   ctracc::app_daemon  ctraccd: the loop, reloads, the control and stream servers, events, Θ;
#   ctracc::app_ctl     ctraccctl (and ctracc-scope): the client, status text, the watch view;
#   ctracc::app_tools   ctracc: offline runs, reports and the model commands;
#   ctracc::app_plantd  ctracc-plantd: the emulated drives' set-up and process.
ctracc_module(app
  SOURCES vector_parsing.cpp seconds_option.cpp signal_wait.cpp systemd_notifier.cpp
          control_cycle.cpp daemon_state_machine.cpp reference_factory.cpp simulated_robot.cpp
          sdo_value.cpp unix_listener.cpp control_socket_server.cpp guarded_main.cpp
          ${PROJECT_BINARY_DIR}/generated/build_info.cpp
  PUBLIC_DEPS ctracc::config ctracc::control ctracc::hal ctracc::model ctracc::safety
              ctracc::telemetry ctracc::traj nlohmann_json::nlohmann_json
  PRIVATE_DEPS ctracc::common fmt::fmt PkgConfig::SYSTEMD)

ctracc_module(app_daemon
  SOURCES daemon_loop.cpp reload_plan.cpp state_dir_lock.cpp loop_snapshot.cpp loop_event.cpp
          event_log.cpp stream_channel.cpp stream_server.cpp theta_store.cpp daemon.cpp
          daemon_sdo.cpp daemon_metrics.cpp daemon_subscription.cpp daemon_process.cpp
  PUBLIC_DEPS ctracc::app ctracc::rt
  PRIVATE_DEPS ctracc::client ctracc::sim ctracc::common fmt::fmt spdlog::spdlog
               PkgConfig::SYSTEMD)

ctracc_module(app_ctl
  SOURCES control_client.cpp status_text.cpp watch_view.cpp
  PUBLIC_DEPS ctracc::app
  PRIVATE_DEPS fmt::fmt)

ctracc_module(app_tools
  SOURCES model_command.cpp offline_run.cpp metrics_report.cpp analysis_commands.cpp
  PUBLIC_DEPS ctracc::app
  PRIVATE_DEPS ctracc::sim fmt::fmt)

ctracc_module(app_plantd
  SOURCES plantd_setup.cpp plantd_process.cpp
  PUBLIC_DEPS ctracc::app ctracc::sim
  PRIVATE_DEPS ctracc::rt fmt::fmt)

add_executable(ctracc ctracc_main.cpp)
target_link_libraries(ctracc PRIVATE ctracc::app_tools CLI11::CLI11 ctracc_build_flags)
install(TARGETS ctracc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(ctraccd ctraccd_main.cpp)
target_link_libraries(ctraccd PRIVATE ctracc::app_daemon CLI11::CLI11 ctracc_build_flags)
install(TARGETS ctraccd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(ctraccctl ctraccctl_main.cpp)
target_link_libraries(ctraccctl PRIVATE ctracc::app_ctl CLI11::CLI11 ctracc_build_flags)
install(TARGETS ctraccctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The unit, the sysusers file and the default /etc/ctracc/ctracc.yaml (systemd/install.cmake).
include(${PROJECT_SOURCE_DIR}/systemd/install.cmake)

# ctracc-plantd: the drives of hal.socketcan emulated on CAN interfaces (logic in sim/ and in
# ctracc::app_plantd, so that tests reach it).
add_executable(ctracc-plantd ctracc_plantd_main.cpp)
target_link_libraries(ctracc-plantd PRIVATE ctracc::app_plantd CLI11::CLI11 ctracc_build_flags)
install(TARGETS ctracc-plantd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Its unit (enabled by the operator), and the systemd-networkd files for vcan0 as examples only:
# installed active they would create vcan0 on every machine running networkd.
install(FILES ${PROJECT_SOURCE_DIR}/systemd/ctracc-plantd.service DESTINATION lib/systemd/system)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/80-vcan0.netdev ${PROJECT_SOURCE_DIR}/systemd/80-vcan0.network
        DESTINATION ${CMAKE_INSTALL_DATADIR}/ctracc/systemd-network)
