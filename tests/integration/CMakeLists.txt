# Whole-daemon tests: ctraccd as a process on the sim HAL, as a user drives it.
ctracc_add_test(test_integration_daemon SOURCES daemon_integration_test.cpp
                LIBS nlohmann_json::nlohmann_json LABELS integration TIMEOUT 600)
# ctracc too: the post-mortem dump is read back with `ctracc report`.
add_dependencies(test_integration_daemon ctraccd ctraccctl ctracc)
ctracc_add_test(test_integration_loop_realtime SOURCES loop_realtime_test.cpp LIBS ctracc::app_daemon
                LABELS integration)
# The loop under random commands, reloads and faults on a free-running clock.
ctracc_add_test(test_integration_daemon_soak SOURCES daemon_soak_test.cpp LIBS ctracc::app_daemon
                LABELS integration threads TIMEOUT 900)
# The daemon's core under stop, reload and fault races, as processes.
ctracc_add_test(test_integration_daemon_safety SOURCES daemon_safety_test.cpp
                LIBS nlohmann_json::nlohmann_json LABELS integration TIMEOUT 900)
add_dependencies(test_integration_daemon_safety ctraccd)
# The motion interface (enable, move, track, hold, disable) as processes on the sim HAL.
ctracc_add_test(test_integration_daemon_motion SOURCES daemon_motion_test.cpp
                LIBS nlohmann_json::nlohmann_json LABELS integration TIMEOUT 900)
# ctracc too: the log's state column is read back with `ctracc report --state moving`.
add_dependencies(test_integration_daemon_motion ctraccd ctraccctl ctracc)
# Setpoint streaming (docs/STREAMING.md) from the C++ and the Python client, as processes.
ctracc_add_test(test_integration_daemon_streaming SOURCES daemon_streaming_test.cpp
                LIBS nlohmann_json::nlohmann_json ctracc::client LABELS integration TIMEOUT 600)
target_include_directories(test_integration_daemon_streaming PRIVATE
                           ${PROJECT_SOURCE_DIR}/src/client/examples)
add_dependencies(test_integration_daemon_streaming ctraccd)
# Teach (hand guiding) with a simulated hand: soft-limit walls, let go, hold.
ctracc_add_test(test_integration_daemon_teach SOURCES daemon_teach_test.cpp
                LIBS nlohmann_json::nlohmann_json LABELS integration TIMEOUT 600)
add_dependencies(test_integration_daemon_teach ctraccd)
# Events (state changes, faults, commands with their peer, reloads) and ctraccctl events.
ctracc_add_test(test_integration_daemon_events SOURCES daemon_events_test.cpp
                LIBS nlohmann_json::nlohmann_json LABELS integration TIMEOUT 300)
add_dependencies(test_integration_daemon_events ctraccd ctraccctl)
# ctraccctl watch in a real terminal: a tmux pane read back with capture-pane.
ctracc_add_test(test_integration_daemon_watch SOURCES daemon_watch_test.cpp
                LIBS nlohmann_json::nlohmann_json LABELS integration TIMEOUT 300)
add_dependencies(test_integration_daemon_watch ctraccd ctraccctl)
# ctracc-scope with real clients: HTTP (cpp-httplib's client) and Debian's Prometheus server.
ctracc_add_test(test_integration_scope SOURCES scope_test.cpp
                LIBS nlohmann_json::nlohmann_json PkgConfig::HTTPLIB LABELS integration TIMEOUT 300)
add_dependencies(test_integration_scope ctraccd ctracc-scope)
