# 3-DOF planar arm (seed 001) under adaptive fuzzy integral sliding-mode control, perturbed plant.
# Values: docs/models/scara_and_planar.md, part B (B.1 Table 3.2 RECOVERED; reference,
# gains and the perturbation PROPOSED there). The same file serves ros2 run, robotctl and tests.
/**:
  ros__parameters:
    use_sim_time: true

plant_sim:
  ros__parameters:
    period_s: 0.001
    substeps: 1
    mode: lockstep
    plant:
      kind: planar3
      joint_names: [joint1, joint2, joint3]
      model:                           # the true arm: +20 % mass, +10 % inertia (PROPOSED 'perturbed')
        L: [0.2, 0.2, 0.2]             # m
        m: [1.2, 1.2, 1.2]                         # kg
        lc: [0.1, 0.1, 0.1]            # m
        I: [0.55, 0.55, 0.55]                         # kg·m²
        g: 9.8
      friction:                        # F = Fv θ̇ + Fc sgn(θ̇) (PROPOSED)
        viscous: [0.3, 0.3, 0.3]
        coulomb: [0.1, 0.1, 0.1]
        time_amplitude: [0.0, 0.0, 0.0]
        time_omega: 0.0
      disturbance:                     # τ_d = D sin(2t) (PROPOSED)
        amplitude: [0.5, 0.5, 0.5]
        omega: 2.0
      # start on the reference: θ(0) = IK(0.45, 0.2, 0), θ̇(0) = J⁻¹ ẋ_d(0)
      q0: [0.03189099895247738, 1.285699886542151, -1.3175908854946283]
      dq0: [0.5044182826347247, -0.5210316872206688, 0.016613404585944187]

controller:
  ros__parameters:
    period_s: 0.001
    joint_names: [joint1, joint2, joint3]
    nominal:                           # what the controller assumes: Table 3.2
      kind: planar3
      L: [0.2, 0.2, 0.2]
      m: [1.0, 1.0, 1.0]
      lc: [0.1, 0.1, 0.1]
      I: [0.5, 0.5, 0.5]
      g: 9.8
    reference:                         # X = 0.35 + 0.1 cos t, Y = 0.2 + 0.1 sin t, φ = 0
      kind: planar_circle
      centre: [0.35, 0.2]
      radius: 0.1
      omega: 1.0
      phi: 0.0
      elbow: 1
    law:
      kind: afismc
      # K_p, K_i tuner (3.2.2.2): 5 triangular sets NB N Z P PB on e and on ė (clipped)
      gain_input_centres: [-0.01, -0.005, 0.0, 0.005, 0.01]
      gain_input_half_width: 0.005
      # outputs Z PS PM P PB on y in [0, 1]; K_p = 10 + 20 y, K_i = 50 + 100 y
      gain_output_centres: [0.0, 0.25, 0.5, 0.75, 1.0]
      gain_output_half_width: 0.25
      # the 25 printed rules, rows ė = NB..PB, columns e = NB..PB (0=Z 1=PS 2=PM 3=P 4=PB);
      # rule 2 and rules 9, 10 corrected by position (docs/models/scara_and_planar.md B.3 item 9)
      kp_rules: [0, 0, 0, 1, 2,
                 0, 1, 1, 1, 2,
                 0, 1, 2, 3, 4,
                 2, 3, 3, 3, 4,
                 2, 3, 4, 4, 4]
      # K_i: entry (ė NB, e N) is Z as printed (UNCERTAIN: PB would keep the table monotone)
      ki_rules: [4, 0, 4, 1, 0,
                 4, 3, 3, 2, 0,
                 3, 3, 2, 1, 0,
                 2, 3, 1, 1, 0,
                 2, 1, 0, 0, 0]
      kp_offset: 10.0
      kp_scale: 20.0
      ki_offset: 50.0
      ki_scale: 100.0
      # K_s tuner (3.2.2.1): 7 sets on s in [-0.01, 0.01] -> 7 output sets LL..LR, NB->LL .. PB->LR
      ks_centres: [-0.01, -0.006666666666666667, -0.0033333333333333335, 0.0,
                   0.0033333333333333335, 0.006666666666666667, 0.01]
      ks_half_width: 0.0033333333333333335
      ks_rules: [0, 1, 2, 3, 4, 5, 6]
      ks_bar: [2.0, 2.0, 2.0]          # N·m: τ_1 = -(K̄_s/y_Ks(0.01)) y_Ks(s), max 2 N·m as ISMC

robotctl:
  ros__parameters:
    duration_s: 10.0
    reach_band: [0.001]                # rad
    window_start_s: 1.0                # B-C2/B-C3 evaluate t >= 1 s
