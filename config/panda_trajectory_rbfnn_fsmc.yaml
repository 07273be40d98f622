# Franka Emika Panda (7 joints) under RBFNN-FSMC (seed 000's law, model-free), driven by a
# planner's trajectories (docs/trajectories.md): the same listed trajectory as
# panda_trajectory_computed_torque.yaml, the paper's law in place of computed torque.
/**:
  ros__parameters:
    use_sim_time: true

plant_sim:
  ros__parameters:
    period_s: 0.001                # 1 kHz, as Franka's torque interface
    substeps: 1
    mode: lockstep
    plant:
      kind: urdf
      model:
        urdf: package://robotctl_ros/arms/panda.urdf
        root_link: base_link
        tip_link: tool0
        armature: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]   # kg·m², PROPOSED rotor inertia at the joint
      q0: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # rad, Franka's "ready" pose

controller:
  ros__parameters:
    period_s: 0.001
    joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
                  panda_joint6, panda_joint7]
    nominal:                       # the controller's model: the same URDF (its limits the
      kind: urdf                   # controller's limits.* defaults)
      urdf: package://robotctl_ros/arms/panda.urdf
      root_link: base_link
      tip_link: tool0
      armature: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    reference:                     # a planner's trajectories (and the listed one)
      kind: trajectory
      send_at_s: [0.5]             # s
      send_files: [package://robotctl_ros/trajectories/panda_reach.yaml]
    law:                           # model-free: no nominal dynamics (the nominal section
      kind: rbfnn_fuzzy_smc        # above gives the controller the URDF's limits only)
      lam: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0]        # 1/s, PROPOSED
      sigmoid_slope: 5.0
      k_max: [60.0, 60.0, 60.0, 60.0, 10.0, 10.0, 10.0]      # N·m, PROPOSED (below the effort limits)
      s_max: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]             # rad/s
      input_centres: [-1.0, -0.6666666666666666, -0.3333333333333333, 0.0,
                      0.3333333333333333, 0.6666666666666666, 1.0]   # NB NM NS Z PS PM PB
      input_width: 0.3333333333333333
      output_levels: [0.0, 0.3333333333333333, 0.6666666666666666, 1.0]  # Z PS PM PB
      rules: [3, 2, 1, 0, 1, 2, 3]
      rbf_centres: [-2.0, -1.0, 0.0, 1.0, 2.0]     # seed 000's network
      rbf_spreads: [0.1, 0.25, 0.4, 0.55, 0.7]
      eta: 1000.0

robotctl:
  ros__parameters:
    duration_s: 4.5
    reach_band: [0.01]             # rad
    window_start_s: 0.5
