# Encode/decode cost per frame of the drive protocols, and one SocketCanBus tick (read + write)
# over the in-memory transport with the emulated drives of the unit tests (sim::PlantDrives).
ctracc_add_bench(bench_hal_codec SOURCES codec_bench.cpp LIBS ctracc::hal ctracc::sim)
target_include_directories(bench_hal_codec PRIVATE ${PROJECT_SOURCE_DIR}/tests/hal)
