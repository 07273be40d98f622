# 3-DOF planar arm (seed 001) under fixed-gain integral sliding-mode control (ISMC), perturbed plant.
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
      kind: ismc
      kp: [20.0, 20.0, 20.0]           # 1/s   (PROPOSED; the AFISMC tuner's midpoint)
      ki: [100.0, 100.0, 100.0]        # 1/s²
      ks: [2.0, 2.0, 2.0]              # N·m, above the 1-2.5 N·m matched perturbation bound
      phi: 0.01                        # boundary layer of sat(s/Φ)

robotctl:
  ros__parameters:
    duration_s: 10.0
    reach_band: [0.001]                # rad
    window_start_s: 1.0                # B-C2/B-C3 evaluate t >= 1 s
