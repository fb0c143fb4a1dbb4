ctracc_add_test(test_rt_spsc_ring SOURCES spsc_ring_test.cpp LIBS ctracc::rt LABELS unit)
ctracc_add_test(test_rt_latency_histogram SOURCES latency_histogram_test.cpp LIBS ctracc::rt
                LABELS unit)
ctracc_add_test(test_rt_periodic_timer SOURCES periodic_timer_test.cpp LIBS ctracc::rt LABELS unit)
ctracc_add_test(test_rt_scheduling SOURCES scheduling_test.cpp LIBS ctracc::rt LABELS unit)
ctracc_add_test(test_rt_hand_over_slot SOURCES hand_over_slot_test.cpp LIBS ctracc::rt
                LABELS unit threads)
ctracc_add_test(test_rt_loop_statistics SOURCES loop_statistics_test.cpp LIBS ctracc::rt
                LABELS unit threads)
