# Planar spring-loaded cable-loop-driven mechanism with non-symmetric compliance (thesis Sec. 3.3,
# Fig. 3.3): the spring sits on the b side of each loop only.
mechanism: planar_nonsymmetric
family: planar_spring_loaded_nonsymmetric
description: Planar 2-DOF spring-loaded cable-loop mechanism, non-symmetric compliance (ch. 3.3)
geometry:
  half_width: 0.25
  half_height: 0.25
springs:
  preload: 40.0           # f_o, N
  stiffness: 0.0          # k, N/m
  # stroke: [-0.0029, 0.1494]  # carriage deformation delta range, m (or one per spring); default: the range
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
  max_actuator_force: 60.0
  servo_kp: 1.0e6           # N/m: far stiffer than the cables, which set the robot's stiffness
  servo_kv: 180.0           # N s/m: under 2 m_slider / timestep (stable while the force saturates), zeta ~ 0.4-0.6 on kp
  # travel: [-0.3677, 0.3677]  # slider range, m (or one [low, high] per slider); default: the range the
  #                              footprint needs, widened 2 %
simulation:
  gravity: false
  timestep: 0.0005        # s: stable with the stiff servo and the light carriages (Simulator.notes)
