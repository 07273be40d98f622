# Single-link flexible arm (seed 002) under the PD baseline (kp = 35, kv = 25), rates from the simulator (true rates).
# Values: docs/models/flexible_arms.md part A (A.1.2 RECOVERED, L DERIVED; gains
# A.3.9 PROPOSED there). The same file serves ros2 run, robotctl and tests.
# ros2 run: remap the controller's input: --ros-args -r joint_states:=ground_truth/joint_states
/**:
  ros__parameters:
    use_sim_time: true

plant_sim:
  ros__parameters:
    period_s: 0.0001                   # 10 kHz: at 1 kHz the sampled loop is unstable (README)
    substeps: 1                        # RK4 h = 0.1 ms; convergence: test_flexible_plant.py
    mode: lockstep
    plant:
      kind: flexible_link
      joint_names: [hub, mode1, mode2]  # θ [rad], modal coordinates q_i [kg^½·m]
      model:                           # seed 002, RECOVERED (L DERIVED from ω1, ω2)
        EI: 6.3                        # N·m²
        rho: 0.32                      # kg/m
        L: 1.00232                     # m: least-squares fit of 10.32 / 77.31 rad/s
        m_tip: 0.1                     # kg
        I_h: 0.0025                    # kg·m²
        gamma0: 0.05                   # 1/s, external (viscous) beam damping
        gamma1: 0.01                   # s, internal (structural) beam damping
        b: 0.1                         # N·m·s/rad, hub friction
        modes: 2
      q0: [0.2, 0.0, 0.0]              # seed 002: x(0) = [0.2 0 0 0.1 0 0]
      dq0: [0.1, 0.0, 0.0]
      velocity_sensors: false          # rates are not measurable (seed 002)

controller:
  ros__parameters:
    period_s: 0.0001                   # 10 kHz: at 1 kHz the sampled loop is unstable (README)
    joint_names: [hub, mode1, mode2]
    reference:                         # θd = sin t, q_d = 0 (seed 002)
      kind: sinusoid
      offset: [0.0, 0.0, 0.0]
      amplitude: [1.0, 0.0, 0.0]
      omega: [1.0, 1.0, 1.0]
    law:
      kind: pd
      kp: [35.0, 0.0, 0.0]             # N·m/rad (seed 002: kp = 35, hub only)
      kd: [25.0, 0.0, 0.0]             # N·m·s/rad (seed 002: kv = 25)

robotctl:
  ros__parameters:
    duration_s: 10.0
    controller_input: ground_truth/joint_states
    reach_band: [0.01]                 # rad (and kg^½·m)
    window_start_s: 2.0                # docs/models/flexible_arms.md A.4: metrics after transients use t >= 2 s
