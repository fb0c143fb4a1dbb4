# Bad: an MIT actuator replying to 000h (the default master id) on the bus of a CiA 402 drive,
# whose NMT commands use 000h too.
robot:
  urdf: ../../../config/urdf/two_link_paper_nominal.urdf
  joints: [joint1, joint2]
loop:
  rate_hz: 250
  stop_ramp_s: 0.2
  lock_memory: false
  fifo_priority: 60                    # where permitted (root in the test VM); else a warning
controller:
  case: ctracc
  kp: 2500
  kv: 100
  hinf: {xi: 0.3, q: 3000, r_inv: 20}
  fuzzy: {structure: single, kappa: 10, lambda_per_s: 0.03, gain: 20, theta_max: 1000}
trajectory:
  type: sinusoids
  period_s: 6.283185307179586
  approach: {max_velocity_rad_s: 2.0, max_acceleration_rad_s2: 4.0}
hal:
  type: socketcan
  sim:                                 # the plant ctracc-plantd integrates
    urdf: ../../../config/urdf/two_link_paper.urdf
    friction: {coulomb_Nm: 80, viscous_Nms: 10, sign: smooth, smooth_velocity_rad_s: 0.05}
    disturbance:
      - {joint: 1, amplitude_Nm: 10, omega_rad_s: 1, phase_rad: 0}
      - {joint: 2, amplitude_Nm: 10, omega_rad_s: 1, phase_rad: 1.5707963267948966}
    substeps: 10
  socketcan:
    joints:
      - {node_id: 1, protocol: cia402}
      - {node_id: 2, protocol: mit}
safety:
  # Wide: at 250 Hz this plant's friction leaves errors of several tenths of a radian even in
  # the offline simulation (docs/PAPER.md), and the one-vCPU VM stalls for tens of ms now and
  # then (and its daemon takes ~0.2 s from the start-up SYNC to its first tick).
  tracking_error_limit_rad: 1.5
  velocity_limit_rad_s: 10
  stale_feedback_ticks: 100          # 0.4 s
  overrun_streak_limit: 100
  reaction: damping
  damping_Nms: 5
