# The first concept of thesis Sec. 3.2 (Fig. 3.1a, workspace Fig. 3.2): a spool on each A_i cable and
# a preloaded spring in line with each B_i cable. Shown to motivate the loop mechanisms of ch. 3.
mechanism: planar_simple_spool
family: planar_spool_spring
description: Planar 2-DOF concept of Sec. 3.2 (Fig. 3.1a), a spool and a spring per cable pair
geometry:
  half_width: 0.25
  half_height: 0.25
springs:
  preload: 40.0           # f_o, N
  stiffness: 0.0          # k, N/m
  # stroke: [-0.3677, 0.3677]  # carriage deformation delta range, m (or one per spring); default: the range
  #                            the footprint needs (exact at the pulleys) widened 2 %
  carriage_damping: 5.0   # c_s, N s/m: losses of each spring carriage's guide, spring and pulleys (viscous:
  #                         no equilibrium changes); 2.5 N at 0.5 m/s, ~6 % of f_o. Settles a push beyond the
  #                         force set (one piece per loop slack: the cables' dampers barely see that motion)
masses:
  end_effector_mass: 0.5
  actuator_mass: 0.05
  carriage_mass: 0.005
cables:
  min_tension: 1.0
  max_tension: 100.0
  cable_stiffness: 2.0e4
  cable_damping: 2.5      # c, axial damping per unit strain rate, N s (span: c/L; about 2 % of critical for the axial mode of the end-effector)
actuators:
  max_actuator_force: 150.0     # N: a spool carries the whole cable tension (f_m = f_a), up to max_tension
  servo_kp: 1.0e6           # N/m: far stiffer than the cables, which set the robot's stiffness
  servo_kv: 180.0           # N s/m: under 2 m_slider / timestep (stable while the force saturates), zeta ~ 0.4-0.6 on kp
simulation:
  gravity: false
  timestep: 0.0005        # s: stable with the stiff servo and the light carriages (Simulator.notes)
