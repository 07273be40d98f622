# A planner's trajectory for the Panda (trajectory_msgs/JointTrajectory's fields, docs/
# trajectories.md): from wherever the arm is, to "ready", out and down, and back to ready.
# Every point carries positions, velocities and accelerations: quintic segments.
joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
              panda_joint6, panda_joint7]
stamp_s: 0.0                     # 0: start on arrival
points:
  - time_from_start: 0.5         # s
    positions: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]          # rad
    velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]                   # rad/s
    accelerations: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]                # rad/s²
  - time_from_start: 1.25
    positions: [0.3, -0.54, 0.15, -2.08, 0.15, 1.735, 0.99]
    velocities: [0.4, 0.33, 0.2, 0.37, 0.2, 0.22, 0.27]
    accelerations: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  - time_from_start: 2.0
    positions: [0.6, -0.3, 0.3, -1.8, 0.3, 1.9, 1.2]
    velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    accelerations: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  - time_from_start: 3.5
    positions: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    accelerations: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
