# Spatial spring-loaded cable-loop-driven 3-DOF translational mechanism (thesis ch. 4, Fig. 4.2):
# three loops along the axes of a regular octahedron of circumradius 0.3 m.
mechanism: spatial_symmetric
family: spatial_spring_loaded_symmetric
description: Spatial 3-DOF spring-loaded cable-loop mechanism, symmetric compliance (ch. 4)
geometry:
  circumradius: 0.3       # a, m
springs:
  preload: 40.0           # f_o, N
  stiffness: 0.0          # k, N/m (q_s = k/f_o; negative enlarges the workspace, Fig. 4.8)
  # stroke: [-0.0012, 0.0634]  # carriage deformation delta range, m (or one per spring); default: the range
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
  max_actuator_force: 40.0
  servo_kp: 1.0e6           # N/m: far stiffer than the cables, which set the robot's stiffness
  servo_kv: 180.0           # N s/m: under 2 m_slider / timestep (stable while the force saturates), zeta ~ 0.4-0.6 on kp
  # travel: [-0.312, 0.312]  # slider range, m (or one [low, high] per slider); default: the range the
  #                              footprint needs, widened 2 %
simulation:
  gravity: false
  timestep: 0.0005        # s: stable with the stiff servo and the light carriages (Simulator.notes)
