# The paper scenario for the daemon's integration tests: the tuned gains (so that the tracking
# error limit of the guard is meaningful), 1 kHz, the in-process simulated plant.
robot:
  urdf: ../../../config/urdf/two_link_paper_nominal.urdf
  joints: [joint1, joint2]
loop:
  rate_hz: 1000
  stop_ramp_s: 0.2
  lock_memory: false
controller:
  case: ctracc
  kp: 40000
  kv: 400
  hinf: {xi: 0.3, q: 3000, r_inv: 20}
  fuzzy: {structure: single, kappa: 10, lambda_per_s: 0.03, gain: 20, theta_max: 1000}
trajectory:
  type: sinusoids
  period_s: 6.283185307179586
  approach: {max_velocity_rad_s: 2.0, max_acceleration_rad_s2: 4.0}
hal:
  type: sim
  sim:
    urdf: ../../../config/urdf/two_link_paper.urdf
    friction: {coulomb_Nm: 80, viscous_Nms: 10, sign: smooth, smooth_velocity_rad_s: 0.05}
    disturbance:
      - {joint: 1, amplitude_Nm: 10, omega_rad_s: 1, phase_rad: 0}
      - {joint: 2, amplitude_Nm: 10, omega_rad_s: 1, phase_rad: 1.5707963267948966}
    substeps: 10
safety:
  tracking_error_limit_rad: 0.5
  stale_feedback_ticks: 20
  reaction: damping
  damping_Nms: 5
