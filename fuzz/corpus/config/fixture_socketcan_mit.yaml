# The paper scenario over SocketCAN with two MIT actuators on vcan0, for the end-to-end tests
# against ctracc-plantd (tests/plantd). 250 Hz and generous staleness limits, because the tests
# may run in a one-vCPU virtual machine.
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
    interfaces: [{name: vcan0, bitrate_bps: 1000000}]
    response_timeout_s: 1.0
    joint_defaults:
      protocol: mit
      # An external gear of 20 after the actuator: +-18 N m x 20 = +-360 N m at the joint,
      # +-65 rad/s / 20 = +-3.25 rad/s; the reply's +-12.5 rad wrap every 0.625 joint rad
      # (the host unwraps).
      units: {gear_ratio: 20}
      mit:
        master_id: 0x000
        ranges: {p_min_rad: -12.5, p_max_rad: 12.5, v_min_rad_s: -65, v_max_rad_s: 65,
                 t_min_Nm: -18, t_max_Nm: 18}
    joints:
      - {node_id: 1}
      - {node_id: 2, units: {direction: -1}}
  plantd:
    mit_timeout_s: 0.5                 # the actuators' CAN timeout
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
