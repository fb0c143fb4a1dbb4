# The atomic file replacement, with failures made real (a file-size limit, a full tmpfs).
ctracc_add_test(test_common_atomic_file_write SOURCES atomic_file_write_test.cpp
                LIBS ctracc::common LABELS unit)
