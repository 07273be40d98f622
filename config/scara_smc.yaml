# SCARA arm (seed 000 part a) under conventional sign-switching SMC,
# the chattering baseline of claims A-C2 and A-C6 (same plant, reference and lambda).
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
      kind: smc
      lam: [2.5, 3.0, 14.0]          # 1/s, same surface as the RBFNN-FSMC scenario
      k: [60.0, 40.0, 100.0]         # K = K_max of the fuzzy gain (docs/models/scara_and_planar.md A-C2)

robotctl:
  ros__parameters:
    duration_s: 10.0
    reach_band: [0.02]       # 2 % of the unit initial error (claim A-C1)
    window_start_s: 3.0      # steady-state window of claims A-C2..A-C4
