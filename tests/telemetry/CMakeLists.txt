ctracc_add_test(test_telemetry_tick_record_layout SOURCES tick_record_layout_test.cpp
                LIBS ctracc::telemetry LABELS unit)
ctracc_add_test(test_telemetry_csv_log_file SOURCES csv_log_file_test.cpp
                LIBS ctracc::telemetry LABELS unit)
ctracc_add_test(test_telemetry_log_writer SOURCES log_writer_test.cpp
                LIBS ctracc::telemetry spdlog::spdlog LABELS unit)
ctracc_add_test(test_telemetry_csv_reader SOURCES telemetry_csv_reader_test.cpp
                LIBS ctracc::telemetry LABELS unit)
ctracc_add_test(test_telemetry_tracking_metrics SOURCES tracking_metrics_test.cpp
                LIBS ctracc::telemetry LABELS unit)
