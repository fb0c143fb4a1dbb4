# The paper scenario over SocketCAN: Chen et al. (2014), Section 4, with the tuned gains of
# config/paper/tuned.yaml, the two joints driven by CiA 402 servo drives (cyclic synchronous
# torque) on one CAN bus at 1 kHz. Without a robot, ctracc-plantd plays the drives and the
# plant of hal.sim on vcan0:
#   sudo ip link add dev vcan0 type vcan && sudo ip link set vcan0 up    (or systemd/80-vcan0.*)
#   ctracc-plantd --config config/paper/two_link_socketcan.yaml &
#   ctraccd --config config/paper/two_link_socketcan.yaml --enable --duration 20
# On the robot PC: name the real interface in hal.socketcan.interfaces (can0, brought up with
# `ip link set can0 type can bitrate 1000000`), the drives' node IDs and units.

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
  kp: 40000                        # tuned: omega_n = 200 rad/s (paper: 100, omega_n = 10 rad/s)
  kv: 400                          # tuned: critical damping 2 omega_n (paper: 20)
  hinf:
    xi: 0.3                          # Step 2: attenuation level
    q: 3000                        # tuned: Q scaled with the tighter loop (paper: 30 I4)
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
  type: socketcan
  # The plant ctracc-plantd integrates behind the emulated drives (ctraccd does not use it).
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

  socketcan:
    # Two drives with the full PDO layout at 1 kHz: 708 bits worst case per tick, 70.8 % of a
    # 1 Mbit/s bus (docs/PROTOCOLS.md, "Bus load"); 1.13 kHz would be the limit.
    interfaces: [{name: vcan0, bitrate_bps: 1000000}]
    host_node_id: 127                # the daemon's heartbeat 77Fh ...
    host_heartbeat_period_s: 0.05    # ... every 50 ms
    joint_defaults:
      protocol: cia402
      # 17-bit encoder on the motor, 100:1 gear; a 2.5 N m motor gives 250 N m at the joint at
      # 1000 per mille (joint 1's effort limit), 0.25 N m per per-mille step.
      units: {counts_per_rev: 131072, gear_ratio: 100, rated_torque_Nm: 2.5}
      cia402:
        pdo: full                    # TPDO1 statusword + position, TPDO2 velocity + torque
        fault_reset: true            # a drive found in Fault at start is reset
        heartbeat_period_s: 0.1      # drive heartbeats (1017h), lost after 0.25 s
        host_heartbeat_timeout_s: 0.3  # the drives stop (Fault) 0.3 s after the daemon's last
    joints:
      - {node_id: 1}
      - {node_id: 2, units: {rated_torque_Nm: 1.5}}   # 150 N m: joint 2's effort limit
  plantd: {}                         # no fault injection (docs/CONFIG.md, hal.plantd)

safety:
  tracking_error_limit_rad: 0.5
  velocity_limit_rad_s: 10
  stale_feedback_ticks: 20           # 20 ms without a TPDO is a fault
  reaction: damping
  damping_Nms: 5

run:
  duration_s: 20
