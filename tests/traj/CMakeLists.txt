ctracc_add_test(test_traj_sinusoid_reference SOURCES sinusoid_reference_test.cpp
                LIBS ctracc::traj LABELS unit)
ctracc_add_test(test_traj_cubic_spline SOURCES cubic_spline_test.cpp LIBS ctracc::traj LABELS unit)
ctracc_add_test(test_traj_csv_reference SOURCES csv_reference_test.cpp LIBS ctracc::traj
                LABELS unit)
ctracc_add_test(test_traj_quintic_move SOURCES quintic_move_test.cpp LIBS ctracc::traj LABELS unit)
ctracc_add_test(test_traj_approach_then_track SOURCES approach_then_track_test.cpp
                LIBS ctracc::traj LABELS unit)
ctracc_add_test(test_traj_rest_quintic SOURCES rest_quintic_test.cpp LIBS ctracc::traj LABELS unit)
ctracc_add_test(test_traj_move_via_rest SOURCES move_via_rest_test.cpp LIBS ctracc::traj
                LABELS unit)
ctracc_add_test(test_traj_reference_limits SOURCES reference_limits_test.cpp LIBS ctracc::traj
                LABELS unit)
ctracc_add_test(test_traj_stream_segment SOURCES stream_segment_test.cpp LIBS ctracc::traj
                LABELS unit)
