# Franka Emika Panda (7 joints) under computed torque, driven by a planner's trajectories
# (docs/trajectories.md): it holds its posture, takes the listed trajectory at 0.5 s as if a
# planner sent it then, and follows whatever trajectory_msgs/JointTrajectory arrives on
# /controller/joint_trajectory (robotctl send-trajectory ...). The same arm and law as
# panda_computed_torque.yaml; panda_trajectory_rbfnn_fsmc.yaml follows the same trajectory
# under the paper's law.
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
    law:
      kind: computed_torque
      kp: [400.0, 400.0, 400.0, 400.0, 400.0, 400.0, 400.0]   # 1/s², ω = 20 rad/s
      kd: [40.0, 40.0, 40.0, 40.0, 40.0, 40.0, 40.0]          # 1/s, ζ = 1

robotctl:
  ros__parameters:
    duration_s: 4.5
    reach_band: [0.01]             # rad
    window_start_s: 0.5
