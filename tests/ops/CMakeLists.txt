# Operation of the daemon (docs/OPERATIONS.md): control socket, ctraccctl, systemd
# notification, Θ persistence, the unit file and the install rules.
ctracc_add_test(test_ops_control_socket_server SOURCES control_socket_server_test.cpp
                LIBS ctracc::app_ctl nlohmann_json::nlohmann_json Threads::Threads LABELS unit)
# bind(2) interposed (a link planted right after it): its own binary.
ctracc_add_test(test_ops_control_socket_mode SOURCES control_socket_mode_test.cpp
                LIBS ctracc::app nlohmann_json::nlohmann_json LABELS unit)
ctracc_add_test(test_ops_status_text SOURCES status_text_test.cpp
                LIBS ctracc::app_ctl nlohmann_json::nlohmann_json LABELS unit)
ctracc_add_test(test_ops_watch_view SOURCES watch_view_test.cpp
                LIBS ctracc::app_ctl nlohmann_json::nlohmann_json LABELS unit)
ctracc_add_test(test_ops_control_client SOURCES control_client_test.cpp
                LIBS ctracc::app_ctl nlohmann_json::nlohmann_json Threads::Threads LABELS unit)
add_dependencies(test_ops_control_client ctraccctl)
ctracc_add_test(test_ops_systemd_notifier SOURCES systemd_notifier_test.cpp LIBS ctracc::app
                LABELS unit)

# systemd-analyze verify needs the unit's ExecStart= binary: the test verifies a copy naming the
# build tree's ctraccd (built first), or /bin/true where there is none.
ctracc_add_test(test_ops_systemd_unit SOURCES systemd_unit_test.cpp LABELS unit)
if(TARGET ctraccd)
  add_dependencies(test_ops_systemd_unit ctraccd)
endif()

# cmake --install of this build tree into temporary prefixes: needs every installed target.
ctracc_add_test(test_ops_install SOURCES install_test.cpp LIBS ctracc::config LABELS unit)
target_compile_definitions(test_ops_install PRIVATE CTRACC_CMAKE_COMMAND="${CMAKE_COMMAND}")
# Every executable of src/app is installed: build them all before this test.
get_property(ops_app_targets DIRECTORY ${PROJECT_SOURCE_DIR}/src/app PROPERTY BUILDSYSTEM_TARGETS)
foreach(target ${ops_app_targets})
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "EXECUTABLE")
    add_dependencies(test_ops_install ${target})
  endif()
endforeach()
ctracc_add_test(test_ops_theta_store SOURCES theta_store_test.cpp LIBS ctracc::app_daemon fmt::fmt
                LABELS unit)

# One daemon per state directory, with real processes.
ctracc_add_test(test_ops_state_dir_lock SOURCES state_dir_lock_test.cpp LIBS ctracc::app_daemon
                LABELS unit)

# The numeric command-line options of the binaries.
ctracc_add_test(test_ops_cli_numbers SOURCES cli_numbers_test.cpp LABELS unit)
add_dependencies(test_ops_cli_numbers ctraccd ctraccctl)
