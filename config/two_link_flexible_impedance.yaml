# Two-link flexible arm (seed 000 b) under impedance control by tracking an impedance
# trajectory on the manifold Ω1 ∩ Ω2 (end-effector tracking + link vibration).
# Values: docs/models/flexible_arms.md part B: plant B.1.2 (PUBLIC, De Luca-Siciliano),
# scenario B.2.3 and gains B.3.5 (PROPOSED there; tuned here, see README). τ2 = lqr is this
# project's reading of the indirect compensation (33); tau2: scalar is the literal identity.
# The same file serves ros2 run, robotctl and tests. The rigid-model baseline:
# two_link_rigid_impedance.yaml.
/**:
  ros__parameters:
    use_sim_time: true

plant_sim:
  ros__parameters:
    period_s: 0.001
    substeps: 1                        # RK4 h = 1 ms (fastest free-joint mode 29 Hz)
    mode: lockstep
    plant:
      kind: two_link_flexible
      joint_names: [theta1, theta2, delta11, delta12, delta21, delta22]
      model:                           # B.1.2, PUBLIC (De Luca & Siciliano 1991)
        rho: [0.2, 0.2]                # kg/m
        l: [0.5, 0.5]                  # m
        EI: [1.0, 1.0]                 # N·m²
        m_h2: 1.0                      # kg
        m_p: 0.1                       # kg
        J_h: [0.1, 0.1]                # kg·m²
        J_p: 0.0005                    # kg·m²
        modes: 2                       # per link: 0.48, 1.80 | 2.18, 15.91 Hz (clamped-mass)
        zeta: 0.005                    # PROPOSED: light structural damping
        J_m: [0.01, 0.01]              # PROPOSED: reflected rotor inertia (README)
        b: [0.0, 0.0]
      external:                        # B.2.3 PROPOSED: a push of 0.5 N in -y for 4 s
        force: [0.0, -0.5]             # N, on the end effector
        on_s: 2.0
        off_s: 6.0
        ramp_s: 0.0
      q0: [0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.0]   # x = (0.5, 0.5) m, at rest
      dq0: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      velocity_sensors: true

controller:
  ros__parameters:
    period_s: 0.001
    joint_names: [theta1, theta2, delta11, delta12, delta21, delta22]
    nominal:
      kind: two_link_flexible         # the true values (no model error)
      rho: [0.2, 0.2]                # kg/m
      l: [0.5, 0.5]                  # m
      EI: [1.0, 1.0]                 # N·m²
      m_h2: 1.0                      # kg
      m_p: 0.1                       # kg
      J_h: [0.1, 0.1]                # kg·m²
      J_p: 0.0005                    # kg·m²
      modes: 2                       # per link: 0.48, 1.80 | 2.18, 15.91 Hz (clamped-mass)
      zeta: 0.005                    # PROPOSED: light structural damping
      J_m: [0.01, 0.01]
      b: [0.0, 0.0]
    reference:                         # x_c: 0.1 m in -x over 5 s, quintic (B.2.3)
      kind: task_line
      coordinates: [tip_x, tip_y]
      start: [0.5, 0.5]
      end: [0.4, 0.5]
      t0: 0.0
      T: 5.0
    law:
      kind: flexible_impedance
      M_d: [1.0, 1.0]                  # kg      (B.2.3: ω_n = 10 rad/s, ζ = 1)
      D_d: [20.0, 20.0]                # N·s/m
      K_d: [100.0, 100.0]              # N/m     (steady yield |F|/K_d = 5 mm)
      Lambda1: [10.0, 10.0]            # 1/s
      Lambda2: [10.0, 10.0, 10.0, 10.0]  # 1/s
      kp: [0.5, 0.5]                  # N·m·s/rad
      tau2: lqr                        # PROPOSED reading of eq. (33) (README); 'scalar' is
      Q_x: 1.0e+6                      #   the literal identity (K_v, epsilon)
      Q_e: 1.0
      design_posture: [0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.0]   # = the arm's q0:
      #                                  τ2 designed once at configure, not on the first sample
      tau_max: 10.0                    # N·m

robotctl:
  ros__parameters:
    duration_s: 10.0
    controller_input: joint_states
    reach_band: [0.001]                # m
    window_start_s: 7.0                # after the force is released
