# hal.socketcan with every key given: two interfaces, a CiA 402 joint with a custom PDO layout
# (objects by name, packed or at an offset) and an MIT joint. Good; tests/plantd checks the
# parsed values.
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
    interfaces:
      - {name: can0, bitrate_bps: 1000000, fd: false}
      - {name: can1, bitrate_bps: 500000, fd: true}
    max_bus_utilization: 0.7
    host_node_id: 100
    host_heartbeat_period_s: 0.02
    response_timeout_s: 0.25
    enable_timeout_s: 3
    receive_buffer_kib: 512
    kernel_timestamps: false
    joints:
      - interface: can0
        node_id: 5
        protocol: cia402
        units: {counts_per_rev: 4096, velocity_counts_per_rev: 40960, gear_ratio: 50,
                direction: -1, offset_rad: 0.1, rated_torque_Nm: 3.2}
        cia402:
          pdo:
            rpdos: [{number: 1, entries: [controlword, target_torque]}]
            tpdos:
              - {number: 1, entries: [statusword, position_actual]}
              - {number: 3, cob_id: 0x3A5, entries: [{object: torque_actual, offset: 2}]}
          configure_pdos: false
          check_device_type: false
          reset_communication: true
          fault_reset: true
          heartbeat_period_s: 0.05
          heartbeat_timeout_s: 0.2
          host_heartbeat_timeout_s: 0.1
          consumer_subindex: 2
      - interface: can1
        node_id: 9
        protocol: mit
        units: {gear_ratio: 6, direction: 1, offset_rad: -0.2}
        mit:
          master_id: 0x100
          set_zero_on_start: true
          ranges: {p_min_rad: -95.5, p_max_rad: 95.5, v_min_rad_s: -30, v_max_rad_s: 30,
                   kp_min: 0, kp_max: 500, kd_min: 0, kd_max: 5, t_min_Nm: -48, t_max_Nm: 48}
  plantd:
    rated_torque_Nm: [3.2, 1.0]
    mit_timeout_s: 0.25
    faults:
      seed: 42
      drop_replies: {fraction: 0.05, after_s: 1}
      delay_replies: {delay_s: 0.01, after_s: 2}
      silence: {joint: 2, after_s: 3}
      drive_fault: {joint: 1, after_s: 4, code: 0x3210}
      stop: {after_s: 5}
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
