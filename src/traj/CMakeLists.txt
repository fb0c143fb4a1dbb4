# ctracc_traj: desired trajectories (paper sinusoids, CSV through a spline, hold, approach move)
# (docs/ARCHITECTURE.md, "Modules").
ctracc_module(traj
  SOURCES
    approach_then_track.cpp
    csv_reference.cpp
    cubic_spline.cpp
    hold_reference.cpp
    quintic_hermite.cpp
    quintic_move.cpp
    reference_limits.cpp
    rest_quintic.cpp move_via_rest.cpp
    sinusoid_reference.cpp
    stream_segment.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS ctracc::common)
