# Franka Emika Panda (7 joints) from its URDF pressing its tool frame onto a table under the
# Fourier-series robust impedance law of seed 003 in its effort form (docs/models/arms.md):
# the tool, tilted 0.5 rad off the vertical, moves 5 cm down along a quintic line and meets the
# table 3.1 cm below its start; the target impedance K_r settles the contact force.
# Over topics in realtime on this project's 2-core test machine the run trips the velocity
# limit (the controller node's ~0.6 ms of Python per sample at 1 kHz; issue 29); in process
# (--mode realtime-inprocess) it holds 1 kHz with no miss (docs/benchmarks.md).
/**:
  ros__parameters:
    use_sim_time: true

plant_sim:
  ros__parameters:
    period_s: 0.001
    substeps: 1
    mode: lockstep
    plant:
      kind: urdf
      model:
        urdf: package://robotctl_ros/arms/panda.urdf
        root_link: base_link
        tip_link: tool0
        armature: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]   # kg·m², PROPOSED
      q0: [0.0, -0.785, 0.0, -2.356, 0.0, 1.071, 0.785]   # rad: "ready", the wrist pitched 0.5 rad
      contact:                     # the table: z = 0.53 m, PROPOSED stiffness
        normal: [0.0, 0.0, 1.0]
        point: [0.0, 0.0, 0.53]
        stiffness: 20000.0         # N/m
        damping: 20.0              # N·s/m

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
    reference:                     # 5 cm straight down from the start pose in 1.5 s
      kind: task_line
      coordinates: [x, 'y', z, phi_x, phi_y, phi_z]   # ('y' quoted: bare, rcl reads a bool)
      start: [0.2449, 0.0, 0.5612, 2.7731, 0.346, -0.8501]
      end: [0.2449, 0.0, 0.5112, 2.7731, 0.346, -0.8501]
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
