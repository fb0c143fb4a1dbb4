# ctracc-plantd: the drive emulation (sim/), its set-up from the YAML (src/app/plantd_*), the
# hal.socketcan / hal.plantd config sections, and the systemd files.
ctracc_add_test(test_plant_drives_bus SOURCES plant_drives_bus_test.cpp
                LIBS ctracc::sim ctracc::safety LABELS unit)

# The end-to-end driver (ctracc-plantd + ctraccd on vcan0). Built here, run only through
# ctracc_add_vcan_test in tests/vcan/CMakeLists.txt (natively where vcan exists, else in the VM),
# and only in the release pass (no_sanitizer there): not built under the sanitizers.
if(NOT CTRACC_SANITIZE)
  add_executable(test_plantd_vcan plantd_vcan_test.cpp)
  target_link_libraries(test_plantd_vcan PRIVATE ctracc::config ctracc::hal
                        nlohmann_json::nlohmann_json GTest::gmock GTest::gtest GTest::gtest_main
                        ctracc_build_flags)
  target_include_directories(test_plantd_vcan PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(test_plantd_vcan PRIVATE
    CTRACC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CTRACC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_dependencies(test_plantd_vcan ctracc-plantd ctraccd ctraccctl)
endif()
ctracc_add_test(test_drive_emulators SOURCES drive_emulators_test.cpp LIBS ctracc::sim LABELS unit)
ctracc_add_test(test_sdo_transfer SOURCES sdo_transfer_test.cpp LIBS ctracc::sim LABELS unit)
ctracc_add_test(test_socketcan_config SOURCES socketcan_config_test.cpp LIBS ctracc::config
                LABELS unit)
add_dependencies(test_socketcan_config ctraccd)
ctracc_add_test(test_plantd_setup SOURCES plantd_setup_test.cpp LIBS ctracc::app_plantd LABELS unit)
add_dependencies(test_plantd_setup ctracc-plantd)
ctracc_add_test(test_plantd_systemd SOURCES plantd_systemd_test.cpp LABELS unit)
add_dependencies(test_plantd_systemd ctracc-plantd)
ctracc_add_test(test_closed_loop_over_can SOURCES closed_loop_over_can_test.cpp LIBS ctracc::app_plantd
                LABELS integration)
# The SDO service's hand-over between threads (also run under ThreadSanitizer).
ctracc_add_test(test_sdo_service_threads SOURCES sdo_service_threads_test.cpp LIBS ctracc::sim
                LABELS unit threads)
