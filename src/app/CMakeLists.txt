# The executables are thin mains; their logic lives in ctracc_app so that tests reach it.
ctracc_module(app
  SOURCES vector_parsing.cpp model_command.cpp control_cycle.cpp reference_factory.cpp offline_run.cpp
          daemon_state_machine.cpp daemon_loop.cpp reload_plan.cpp state_dir_lock.cpp seconds_option.cpp
          metrics_report.cpp analysis_commands.cpp loop_snapshot.cpp daemon.cpp daemon_sdo.cpp daemon_metrics.cpp daemon_subscription.cpp daemon_process.cpp
          signal_wait.cpp
          loop_event.cpp event_log.cpp unix_listener.cpp control_socket_server.cpp stream_channel.cpp stream_server.cpp control_client.cpp sdo_value.cpp status_text.cpp watch_view.cpp systemd_notifier.cpp
          theta_store.cpp simulated_robot.cpp plantd_setup.cpp plantd_process.cpp
          ${PROJECT_BINARY_DIR}/generated/build_info.cpp
  PUBLIC_DEPS ctracc::client ctracc::model ctracc::control ctracc::config ctracc::safety ctracc::sim ctracc::traj
              ctracc::telemetry ctracc::hal ctracc::rt nlohmann_json::nlohmann_json
  PRIVATE_DEPS ctracc::common fmt::fmt spdlog::spdlog PkgConfig::SYSTEMD)

add_executable(ctracc ctracc_main.cpp)
target_link_libraries(ctracc PRIVATE ctracc::app CLI11::CLI11 ctracc_build_flags)
install(TARGETS ctracc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(ctraccd ctraccd_main.cpp)
target_link_libraries(ctraccd PRIVATE ctracc::app CLI11::CLI11 ctracc_build_flags)
install(TARGETS ctraccd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(ctraccctl ctraccctl_main.cpp)
target_link_libraries(ctraccctl PRIVATE ctracc::app CLI11::CLI11 ctracc_build_flags)
install(TARGETS ctraccctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The unit, the sysusers file and the default /etc/ctracc/ctracc.yaml (systemd/install.cmake).
include(${PROJECT_SOURCE_DIR}/systemd/install.cmake)

# ctracc-plantd: the drives of hal.socketcan emulated on CAN interfaces (logic in sim/ and in
# plantd_setup.cpp / plantd_process.cpp, so that tests reach it).
add_executable(ctracc-plantd ctracc_plantd_main.cpp)
target_link_libraries(ctracc-plantd PRIVATE ctracc::app CLI11::CLI11 ctracc_build_flags)
install(TARGETS ctracc-plantd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Its unit (enabled by the operator), and the systemd-networkd files for vcan0 as examples only:
# installed active they would create vcan0 on every machine running networkd.
install(FILES ${PROJECT_SOURCE_DIR}/systemd/ctracc-plantd.service DESTINATION lib/systemd/system)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/80-vcan0.netdev ${PROJECT_SOURCE_DIR}/systemd/80-vcan0.network
        DESTINATION ${CMAKE_INSTALL_DATADIR}/ctracc/systemd-network)
