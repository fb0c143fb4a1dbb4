# hal: CAN link, drive protocol codecs, bus-load estimate, SocketCanBus against the emulated
# drives of sim/ (sim::PlantDrives).
ctracc_add_test(test_can_link SOURCES can_link_test.cpp LIBS ctracc::hal LABELS unit)

# Wire-level test of the real SocketCAN transport on vcan0. It skips where vcan0 does not exist
# (like this machine, whose kernel has no PF_CAN) and fails instead when CTRACC_REQUIRE_VCAN=1.
# The VM harness registers the run inside the vcan virtual machine (label vcan).
ctracc_add_test(test_socketcan_link SOURCES socketcan_link_test.cpp LIBS ctracc::hal ctracc::sim
                LABELS unit TIMEOUT 60)

ctracc_add_test(test_canopen_codec SOURCES canopen_codec_test.cpp LIBS ctracc::hal LABELS unit)
ctracc_add_test(test_cia402_state SOURCES cia402_state_test.cpp LIBS ctracc::hal LABELS unit)
ctracc_add_test(test_mit_codec SOURCES mit_codec_test.cpp LIBS ctracc::hal LABELS unit)
ctracc_add_test(test_joint_units SOURCES joint_units_test.cpp LIBS ctracc::hal LABELS unit)
ctracc_add_test(test_codec_fuzz SOURCES codec_fuzz_test.cpp LIBS ctracc::hal LABELS unit)
ctracc_add_test(test_bus_load SOURCES bus_load_test.cpp LIBS ctracc::hal LABELS unit)
ctracc_add_test(test_bus_plan SOURCES bus_plan_test.cpp LIBS ctracc::hal LABELS unit)
ctracc_add_test(test_socketcan_bus SOURCES socketcan_bus_test.cpp LIBS ctracc::hal ctracc::sim
                LABELS unit)
# Regressions found by the fuzz/ harnesses (docs/TESTING.md, "Fuzzing").
ctracc_add_test(test_codec_regression SOURCES codec_regression_test.cpp LIBS ctracc::hal
                LABELS unit)
