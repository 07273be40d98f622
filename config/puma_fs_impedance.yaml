# PUMA 560 with PMDC motors against a stiff wall (seed 003) under Fourier-series robust impedance control (voltage commands).
# Values: docs/models/puma_pmdc.md (kinematics and inertias PUBLIC, wall and gains
# RECOVERED, motors and adaptation PROPOSED there). The same file serves ros2 run, robotctl
# and tests.
/**:
  ros__parameters:
    use_sim_time: true

plant_sim:
  ros__parameters:
    period_s: 0.0001                   # 10 kHz: at 1 kHz the FS loop saturates (README)
    substeps: 1                        # RK4 h = 0.1 ms (electrical L/R = 0.79 ms)
    mode: lockstep
    plant:
      kind: puma560_pmdc
      joint_names: [joint1, joint2, joint3, joint4, joint5, joint6]
      model:                           # PUBLIC: Corke & Armstrong-Hélouvry 1994 (RTB Puma560)
        a: [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0]                 # m  (standard DH, Corke/Paul)
        d: [0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0]                # m  (d1 = 0: base at the shoulder)
        alpha: [1.5707963267948966, 0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, 0.0]
        m: [0.0, 17.4, 4.8, 0.82, 0.34, 0.09]                   # kg
        r_c: [0.0, 0.0, 0.0,  -0.3638, 0.006, 0.2275,  -0.0203, -0.0141, 0.070,
              0.0, 0.019, 0.0,  0.0, 0.0, 0.0,  0.0, 0.0, 0.032]  # m, in DH frame j
        inertia: [0.0, 0.35, 0.0,  0.13, 0.524, 0.539,  0.066, 0.086, 0.0125,
                  1.8e-3, 1.3e-3, 1.8e-3,  0.3e-3, 0.4e-3, 0.3e-3,  0.15e-3, 0.15e-3, 0.04e-3]
        g: 9.81
      motors:                          # PROPOSED set S2 of the docs/models/puma_pmdc.md (1.4): [38] not recovered
        R: [1.26, 1.26, 1.26, 1.26, 1.26, 1.26]                 # Ω
        L: [0.001, 0.001, 0.001, 0.001, 0.001, 0.001]           # H
        K_b: [0.26, 0.26, 0.26, 0.26, 0.26, 0.26]               # V·s/rad
        K_m: [0.26, 0.26, 0.26, 0.26, 0.26, 0.26]               # N·m/A
        J_m: [2.0e-4, 2.0e-4, 2.0e-4, 2.0e-4, 2.0e-4, 2.0e-4]   # kg·m²
        B_m: [1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3]   # N·m·s/rad
        r: [0.02, 0.02, 0.02, 0.02, 0.02, 0.02]                 # 50:1 (feasibility, docs/models/puma_pmdc.md 1.4)
        v_max: 60.0                                             # V (seed 003)
      wall:                            # seed 003: x = 0.55 m, 5000 N/m
        x_e: 0.55
        k_e: 5000.0
      q0: [2.3358, 1.5480, 0.1431, -1.6952, 0.7725, -0.6125]     # rad (seed 003)
      dq0: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      I0: [0.0, -0.685, -0.672, -0.0015, 0.0004, 0.0]            # A: holds the arm (r K_m⁻¹ g(q0))

controller:
  ros__parameters:
    period_s: 0.0001                   # 10 kHz: at 1 kHz the FS loop saturates (README)
    joint_names: [joint1, joint2, joint3, joint4, joint5, joint6]
    limits:                            # the amplifiers' ±60 V (seed 003), on the command too
      effort: [60.0, 60.0, 60.0, 60.0, 60.0, 60.0]                 # V
    nominal:                           # the kinematics the law uses (J_a, φ)
      kind: puma560
      a: [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0]                 # m  (standard DH, Corke/Paul)
      d: [0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0]                # m  (d1 = 0: base at the shoulder)
      alpha: [1.5707963267948966, 0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, 0.0]
      m: [0.0, 17.4, 4.8, 0.82, 0.34, 0.09]                   # kg
      r_c: [0.0, 0.0, 0.0,  -0.3638, 0.006, 0.2275,  -0.0203, -0.0141, 0.070,
            0.0, 0.019, 0.0,  0.0, 0.0, 0.0,  0.0, 0.0, 0.032]  # m, in DH frame j
      inertia: [0.0, 0.35, 0.0,  0.13, 0.524, 0.539,  0.066, 0.086, 0.0125,
                1.8e-3, 1.3e-3, 1.8e-3,  0.3e-3, 0.4e-3, 0.3e-3,  0.15e-3, 0.15e-3, 0.04e-3]
      g: 9.81
    reference:                         # seed 003: 0.2 m circle from x_d(0) = [0.4, -0.2, 0.4, π/2, π/4, 0]
      kind: task_circle
      centre: [0.4, 0.0, 0.4]          # m (docs/models/puma_pmdc.md 2: the only centre that fits the figures)
      radius: 0.2
      omega: 3.141592653589793         # rad/s (PROPOSED: contact at 0.27 s)
      orientation: [1.5707963267948966, 0.7853981633974483, 0.0]
    law:
      kind: fs_impedance
      M_d: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]          # seed 003
      D_d: [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]
      K_d: [1500.0, 1500.0, 1500.0, 1500.0, 1500.0, 1500.0]
      kp: 8000.0                                 # seed 003
      kd: 80.0
      harmonics: 2                                # 5 Fourier terms (seed 003)
      omega_f: 3.141592653589793                  # PROPOSED: the trajectory frequency
      gamma: 1.0e+6                               # PROPOSED; the reconstruction's 2e6 is unstable sampled (README)
      Q: [1.0e+4, 1.0]                           # PROPOSED
      sigma: 0.0                                  # seed 003
      W0: 0.0                                     # seed 003: FS coefficients start at zero
      dx_r0: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]       # PROPOSED: the arm starts at rest

robotctl:
  ros__parameters:
    duration_s: 4.0                    # two revolutions (PROPOSED)
    reach_band: [0.002]                # m (seed 003: steady error ~2e-3 m)
    window_start_s: 2.0
