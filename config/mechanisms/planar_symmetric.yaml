# Planar spring-loaded cable-loop-driven mechanism with symmetric compliance (thesis Sec. 3.4,
# Fig. 3.4): two loops along the diagonals A_iB_i of a 0.5 m square, each with one slider and
# one preloaded spring coupling its two sides. The project's default mechanism.
mechanism: planar_symmetric
family: planar_spring_loaded_symmetric
description: Planar 2-DOF spring-loaded cable-loop mechanism, symmetric compliance (ch. 3.4)
geometry:
  half_width: 0.25        # x_b2, m
  half_height: 0.25       # y_b2, m
springs:
  preload: 40.0           # f_o at P_o (centre), N
  stiffness: 40.0         # k, N/m (kr/f_o = 0.25, well under the corner limit sqrt(2), Eq. 3.46)
  # stroke: [-0.0015, 0.0747]  # carriage deformation delta range, m (or one per spring); default: the range
  #                            the footprint needs (exact at the pulleys) widened 2 %
  carriage_damping: 5.0   # c_s, N s/m: losses of each spring carriage's guide, spring and pulleys (viscous:
  #                         no equilibrium changes); 2.5 N at 0.5 m/s, ~6 % of f_o. Settles a push beyond the
  #                         force set (one piece per loop slack: the cables' dampers barely see that motion)
masses:
  end_effector_mass: 0.5  # m_p, kg
  actuator_mass: 0.05     # m_m, slider, kg
  carriage_mass: 0.005    # spring carriage D_i with pulleys C_i, J_i, kg
cables:
  min_tension: 1.0        # f_min kept in every cable by the controller (slack alarm at half), N
  max_tension: 100.0      # cable rating, N
  cable_stiffness: 2.0e4  # EA, N (1 mm Dyneema-like line)
  cable_damping: 2.5      # c, axial damping per unit strain rate, N s (span: c/L; about 2 % of critical for the axial mode of the end-effector)
actuators:
  max_actuator_force: 40.0  # N (|f_m| <= f_s/2 in the workspace, Eq. 3.43)
  servo_kp: 1.0e6           # N/m: far stiffer than the cables, which set the robot's stiffness
  servo_kv: 180.0           # N s/m: under 2 m_slider / timestep (stable while the force saturates), zeta ~ 0.4-0.6 on kp
  # travel: [-0.3677, 0.3677]  # slider range, m (or one [low, high] per slider); default: the range the
  #                              footprint needs, widened 2 %
simulation:
  gravity: false          # the thesis's mechanisms work in a horizontal plane
  timestep: 0.0005        # s: stable with the stiff servo and the light carriages (Simulator.notes)
