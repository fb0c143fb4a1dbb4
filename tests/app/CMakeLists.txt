ctracc_add_test(test_app_model_command SOURCES model_command_test.cpp
                LIBS nlohmann_json::nlohmann_json LABELS unit)
ctracc_add_test(test_app_analysis_commands SOURCES analysis_commands_test.cpp
                LIBS nlohmann_json::nlohmann_json LABELS unit TIMEOUT 600)
add_dependencies(test_app_model_command ctracc ctraccd)
add_dependencies(test_app_analysis_commands ctracc)
ctracc_add_test(test_app_control_cycle SOURCES control_cycle_test.cpp LIBS ctracc::app LABELS unit)
ctracc_add_test(test_app_guarded_main SOURCES guarded_main_test.cpp LIBS ctracc::app LABELS unit)
ctracc_add_test(test_app_simulated_robot SOURCES simulated_robot_test.cpp LIBS ctracc::app
                LABELS unit)
ctracc_add_test(test_app_daemon_state_machine SOURCES daemon_state_machine_test.cpp
                LIBS ctracc::app LABELS unit)
ctracc_add_test(test_app_reload_plan SOURCES reload_plan_test.cpp LIBS ctracc::app_daemon LABELS unit)
ctracc_add_test(test_app_version SOURCES version_test.cpp LIBS ctracc::app LABELS unit)
target_compile_definitions(test_app_version PRIVATE CTRACC_EXPECTED_VERSION="${PROJECT_VERSION}")
add_dependencies(test_app_version ctracc ctraccd ctraccctl ctracc-plantd ctracc-scope)
ctracc_add_test(test_app_event_log SOURCES event_log_test.cpp LIBS ctracc::app_daemon LABELS unit)
ctracc_add_test(test_app_sdo_value SOURCES sdo_value_test.cpp LIBS ctracc::app LABELS unit)
# The signalfd wait of ctraccd's and ctracc-plantd's process mains, with signals sent to itself.
ctracc_add_test(test_app_signal_wait SOURCES signal_wait_test.cpp LIBS ctracc::app LABELS unit)
