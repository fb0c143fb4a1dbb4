# The paper scenario: Chen et al. (2014), Section 4, on the in-process simulated plant.
# Every choice the paper leaves open is stated here; docs/PAPER.md compares the results.
# `ctracc compare --config config/paper/two_link.yaml` runs its three cases; `ctraccd` runs it
# in real time (hal: {type: sim}).

robot:
  # The controller's nominal model: the paper's arm with both link masses 20 % lower than the
  # actual ones (the structured uncertainty; the paper gives no nominal numbers).
  urdf: ../urdf/two_link_paper_nominal.urdf
  joints: [joint1, joint2]
  gravity_m_s2: [0, 0, -9.81]        # g = 9.81, the arm moves in the vertical x-z plane

loop:
  rate_hz: 1000                      # 1 kHz control; the torque is held between ticks
  fifo_priority: 80                  # ctraccd: SCHED_FIFO 80 (a warning, and on, where refused)

controller:
  case: ctracc                       # Case 3 (23); `ctracc sim --case` overrides it
  kp: 100                            # Step 1: Kp = diag(100, 100)
  kv: 20                             # Step 1: Kv = diag(20, 20) (critical damping)
  hinf:
    xi: 0.3                          # Step 2: attenuation level
    q: 30                            # Step 2: Q = 30 I4
    r_inv: 20                        # Step 2: R^-1 = 20 I2
  fuzzy:
    structure: single                # Step 4: one rule base on z = (q1, dq1, q2, dq2): 5^4 = 625 rules
    position_labels: {centres: [-1, -0.5, 0, 0.5, 1], sigma: 0.2124}   # NB NS ZO PS PB
    velocity_labels: {centres: [-1, -0.5, 0, 0.5, 1], sigma: 0.2124}
    kappa: 10                        # Step 4's "epsilon = 10", the constant of (9)
    lambda_per_s: 0.03               # Step 4: lambda of (10)
    gain: 20                         # Step 4: L = diag(20, ..., 20)
    theta_initial: 0                 # not given in the paper: the adaptation starts from zero
    theta_max: 1000                  # hard cap of every Theta_l (rad/s^2); not in the paper

trajectory:
  type: sinusoids                    # qd1 = 0.5 cos t + 0.2 sin 3t; qd2 = -0.2 sin 2t - 0.5 cos t
  sinusoids:
    - terms: [{omega_rad_s: 1, cos: 0.5}, {omega_rad_s: 3, sin: 0.2}]
    - terms: [{omega_rad_s: 2, sin: -0.2}, {omega_rad_s: 1, cos: -0.5}]
  period_s: 6.283185307179586        # 2 pi: the cycle of eq. (24)
  # ctraccd first moves from where the arm is to the trajectory's start, arriving with its start
  # velocity (qd1 starts at 0.6 rad/s) and acceleration; ctracc sim starts at qd(0) instead.
  approach: {max_velocity_rad_s: 2.0, max_acceleration_rad_s2: 4.0}

hal:
  type: sim
  sim:
    urdf: ../urdf/two_link_paper.urdf  # the "actual" parameters printed in Section 4
    friction:
      coulomb_Nm: 80                 # F = 80 sgn(dq) + 10 dq on each joint
      viscous_Nms: 10
      # A hard sgn makes a fixed-step simulation chatter without converging (PAPER.md); the sign
      # is smoothed as tanh(dq / 0.05 rad/s). docs/PAPER.md shows the metrics' convergence in
      # the sub-step and their sensitivity to this width.
      sign: smooth
      smooth_velocity_rad_s: 0.05
    disturbance:                     # payload delta(t) = [10 sin t, 10 cos t] N m
      - {joint: 1, amplitude_Nm: 10, omega_rad_s: 1, phase_rad: 0}
      - {joint: 2, amplitude_Nm: 10, omega_rad_s: 1, phase_rad: 1.5707963267948966}
    substeps: 10                     # RK4 at 0.1 ms
    # initial_position_rad absent: q(0) = qd(0), dq(0) = 0 as in the paper

safety:
  # The offline cases run through the daemon's guard too. The limits are wide enough not to
  # interfere with the paper's comparison (Case 1 tracks poorly by design); the torques stay
  # within the URDF's effort limits.
  tracking_error_limit_rad: 3.0
  velocity_limit_rad_s: 10

run:
  duration_s: 20                     # the paper's simulation length
