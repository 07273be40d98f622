# Franka Emika Panda pressing a probe onto a compliant table with friction, simulated by MuJoCo
# (plant kind mujoco: robotctl_ros/arms/panda_table.xml, the Panda's URDF arm with a 2 cm
# spherical probe at tool0, written by scripts/arms.py), under the Fourier-series robust
# impedance law in its effort form, the controller's nominal model the same URDF. What the
# compiled URDF plant cannot do: MuJoCo's soft contact (solref 10 ms) and friction cone (0.8).
# The tool moves 3 cm down from its start; the probe meets the table after 1.1 cm.
# Over topics in realtime on this project's 2-core test machine the run trips the velocity
# limit (the controller node's ~0.6 ms of Python per sample at 1 kHz; issue 29); in process
# (--mode realtime-inprocess) it holds 1 kHz with no miss (docs/benchmarks.md).
/**:
  ros__parameters:
    use_sim_time: true

plant_sim:
  ros__parameters:
    period_s: 0.001
    substeps: 1                    # one mj_step (RK4) per sample
    mode: lockstep
    plant:
      kind: mujoco
      model: package://robotctl_ros/arms/panda_table.xml
      joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
                    panda_joint6, panda_joint7]
      integrator: RK4
      tool_site: tool              # the probe's centre: the ground truth's task coordinates
      force_sensor: tool_force     # the probe's contact force: the wrench
      q0: [0.0, -0.785, 0.0, -2.356, 0.0, 1.071, 0.785]   # rad: as panda_fs_impedance_table

controller:
  ros__parameters:
    period_s: 0.001
    joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
                  panda_joint6, panda_joint7]
    nominal:                       # the tool frame's kinematics and ĝ(q) of the effort form
      kind: urdf
      urdf: package://robotctl_ros/arms/panda.urdf
      root_link: base_link
      tip_link: tool0
      armature: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    reference:                     # 3 cm straight down from the start pose in 1.5 s
      kind: task_line
      coordinates: [x, 'y', z, phi_x, phi_y, phi_z]   # ('y' quoted: bare, rcl reads a bool)
      start: [0.2449, 0.0, 0.5612, 2.7731, 0.346, -0.8501]
      end: [0.2449, 0.0, 0.5312, 2.7731, 0.346, -0.8501]
      t0: 0.5
      T: 1.5
    law:
      kind: fs_impedance
      output: effort               # τ = J_aᵀ u + ĝ(q) - k_q q̇ (a torque-driven arm)
      k_q: 5.0                     # N·m·s/rad: holds the redundant arm's self-motion, PROPOSED
      M_d: [2.0, 2.0, 2.0, 0.2, 0.2, 0.2]          # PROPOSED target impedance
      D_d: [200.0, 200.0, 200.0, 20.0, 20.0, 20.0]
      K_d: [1500.0, 1500.0, 1500.0, 100.0, 100.0, 100.0]
      kp: 1000.0                  # PROPOSED (k_d·T_s against the wrist's small inertias
      kd: 20.0                    # bounds k_d at 1 kHz)
      harmonics: 2
      omega_f: 3.141592653589793
      gamma: 200.0                 # PROPOSED
      Q: [1.0e+4, 1.0]
      sigma: 0.0
      W0: 0.0
      dx_r0: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

robotctl:
  ros__parameters:
    duration_s: 6.0
    reach_band: [0.005]            # m
    window_start_s: 4.0
