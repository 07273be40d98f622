# The pendulum swung up by 90° in 2 s on a minimum-jerk path under PID, at 1 kHz.
# robotctl simulate|run this file; ros2 run robotctl_ros plant_sim / controller --ros-args
# --params-file this file.
/**:
  ros__parameters:
    use_sim_time: true

plant_sim:
  ros__parameters:
    period_s: 0.001
    plant:
      kind: pendulum
      joint_names: [pivot]
      model: {m: 1.0, l: 0.5, b: 0.05}

controller:
  ros__parameters:
    period_s: 0.001
    joint_names: [pivot]
    reference:
      kind: min_jerk
      q_start: [0.0]
      q_goal: [1.5707963267948966]
      duration_s: 2.0
    law:
      kind: pid
      kp: [100.0]
      ki: [300.0]
      kd: [10.0]
      i_max: [0.05]

robotctl:
  ros__parameters:
    duration_s: 4.0
    reach_band: [0.01]
    window_start_s: 3.0
