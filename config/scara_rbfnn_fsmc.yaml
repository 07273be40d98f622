# SCARA arm (seed 000 part a) under RBFNN-based fuzzy sliding-mode control.
# One file for `ros2 run robotctl_ros <exe> --ros-args --params-file`, `robotctl run|simulate`
# and the tests. Values tagged PROPOSED/RECONSTRUCTED come from docs/models/
# scara_and_planar.md (sections A.1-A.3); units are in `robotctl params` and the README.
/**:
  ros__parameters:
    use_sim_time: true

plant_sim:
  ros__parameters:
    period_s: 0.001          # 1 kHz sampling, zero-order-held command
    substeps: 1              # RK4 steps per period (1 vs 16 differ < 1e-5: test_scara_model)
    mode: lockstep
    plant:
      kind: scara
      joint_names: [joint1, joint2, joint3]
      model:                 # PROPOSED unit values (the paper's table was an image)
        m: [1.0, 1.0, 1.0]   # kg
        l: [1.0, 1.0]        # m
        g: 9.8               # m/s^2
      friction:              # RECONSTRUCTED reading (12, 0.2, 3, 3) of seed 000
        viscous: [12.0, 12.0, 12.0]
        coulomb: [0.2, 0.2, 0.2]
        time_amplitude: [3.0, 3.0, 3.0]
        time_omega: 3.0
      disturbance:           # RECONSTRUCTED tau1 = 5 sin(2t)
        amplitude: [5.0, 5.0, 5.0]
        omega: 2.0
      q0: [0.0, 0.0, 0.0]    # PROPOSED so that e(0) = -1 on every joint
      dq0: [0.0, 0.0, 0.0]

controller:
  ros__parameters:
    period_s: 0.001
    joint_names: [joint1, joint2, joint3]
    reference:               # q_d = 1 + 0.1 sin(pi t), RECONSTRUCTED
      kind: sinusoid
      offset: [1.0, 1.0, 1.0]
      amplitude: [0.1, 0.1, 0.1]
      omega: [3.141592653589793, 3.141592653589793, 3.141592653589793]
      phase: [0.0, 0.0, 0.0]
    law:
      kind: rbfnn_fuzzy_smc
      lam: [2.5, 3.0, 14.0]          # 1/s, PROPOSED per joint
      sigmoid_slope: 5.0             # PROPOSED (a = 1 literal reading leaves 0.08 rad error)
      k_max: [60.0, 40.0, 100.0]     # N·m, N·m, N; PROPOSED
      s_max: [1.0, 1.0, 1.0]
      input_centres: [-1.0, -0.6666666666666666, -0.3333333333333333, 0.0,
                      0.3333333333333333, 0.6666666666666666, 1.0]   # NB NM NS Z PS PM PB
      input_width: 0.3333333333333333
      output_levels: [0.0, 0.3333333333333333, 0.6666666666666666, 1.0]  # Z PS PM PB
      rules: [3, 2, 1, 0, 1, 2, 3]   # NB->PB NM->PM NS->PS Z->Z PS->PS PM->PM PB->PB
      rbf_centres: [-2.0, -1.0, 0.0, 1.0, 2.0]     # RECOVERED range -2..2
      rbf_spreads: [0.1, 0.25, 0.4, 0.55, 0.7]     # RECOVERED range 0.1..0.7
      eta: 1000.0                    # PROPOSED learning rate

robotctl:
  ros__parameters:
    duration_s: 10.0
    reach_band: [0.02]       # 2 % of the unit initial error (claim A-C1)
    window_start_s: 3.0      # steady-state window of claims A-C2..A-C4
