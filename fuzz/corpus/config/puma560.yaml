# A six-axis example: the PUMA 560 (config/urdf/puma560.urdf) on the in-process simulated plant.
# The nominal model is the URDF itself; the "true" robot is the same arm with friction and a
# disturbance, so the compensation terms have something to do. For a real arm, set
# hal.type: socketcan and describe the drives (docs/PROTOCOLS.md).

robot:
  urdf: urdf/puma560.urdf
  joints: [joint1, joint2, joint3, joint4, joint5, joint6]

loop:
  rate_hz: 1000
  fifo_priority: 80

controller:
  case: ctracc
  kp: [400, 400, 400, 900, 900, 900]
  kv: [40, 40, 40, 60, 60, 60]
  hinf: {xi: 0.3, q: 100, r_inv: 20}
  fuzzy:
    structure: per_joint             # one 25-rule base per joint on (q_i, dq_i): the extension
    kappa: 10                        # of the paper for n >= 3 (5^12 rules would not fit)
    lambda_per_s: 0.03
    gain: 200
    theta_max: 200

trajectory:
  type: sinusoids                    # small motions around the nominal pose qn of the toolbox
  sinusoids:
    - {offset_rad: 0.0,    terms: [{omega_rad_s: 0.5, sin: 0.4}]}
    - {offset_rad: 0.785,  terms: [{omega_rad_s: 0.5, cos: 0.2}]}
    - {offset_rad: -0.5,   terms: [{omega_rad_s: 1.0, sin: 0.3}]}
    - {offset_rad: 0.0,    terms: [{omega_rad_s: 1.0, sin: 0.5}]}
    - {offset_rad: 0.785,  terms: [{omega_rad_s: 1.0, cos: 0.3}]}
    - {offset_rad: 0.0,    terms: [{omega_rad_s: 2.0, sin: 0.5}]}
  approach: {max_velocity_rad_s: 1.0, max_acceleration_rad_s2: 2.0}

hal:
  type: sim
  sim:
    urdf: urdf/puma560.urdf
    friction:
      coulomb_Nm: [2.0, 2.0, 1.5, 0, 0, 0]   # the wrist links are light (D66 = 4e-5 kg m^2)
      viscous_Nms: [1.0, 1.0, 0.8, 0, 0, 0]
      sign: smooth
      smooth_velocity_rad_s: 0.05
    disturbance:
      - {joint: 2, amplitude_Nm: 5, omega_rad_s: 1, phase_rad: 0}
    substeps: 4

safety:
  tracking_error_limit_rad: 0.3
  reaction: damping
  damping_Nms: [20, 20, 5, 1, 0.5, 0.04]   # below 2 D_jj / dt per joint (checked)

telemetry:
  decimation: 1

run:
  duration_s: 15                     # more than one period of the trajectory (4 pi s)
