# Planar 2-DOF decoupled non-redundant cable-loop-driven slider mechanism (thesis ch. 7, Fig. 7.1):
# four sliders on the edges of a 0.5 m square, per axis a drive belt (actuator, two sliders, two
# connectors) and an assist loop whose halves each carry two strands of a P-slider span.
# Routing reading and segment order: cableloop_sim/families/decoupled.py.
mechanism: planar_decoupled
family: planar_decoupled
description: Planar 2-DOF decoupled cable-loop slider mechanism, drive and assist routings (ch. 7)
geometry:
  half_width: 0.25        # s_x: S3/S4 run on x = +-s_x, m
  half_height: 0.25       # s_y: S1/S2 run on y = +-s_y, m
routing:
  # Drive pieces in belt order; l_11 = first two, l_12 = next two, l_13 = last (Sec. 7.2).
  # l_12 = l_11 + l_13 as in Fig. 7.3, and l_11 = l_13, so f_o1 = 2 f_o2 balances (7.33)/(7.34).
  drive_lengths_x: [0.3, 0.3, 0.6, 0.6, 0.6]   # A1S2 S2C2 C2S1 S1C1 C1A1, m
  assist_length_x: 1.2                          # l_2, each half of the x assist loop, m (> 4 s_x)
  drive_lengths_y: [0.3, 0.3, 0.6, 0.6, 0.6]   # A2S4 S4C4 C4S3 S3C3 C3A2, m
  assist_length_y: 1.2                          # l_2 of y, m (> 4 s_y)
  cable_names: [x_a1s2, x_s2c2, x_c2s1, x_s1c1, x_c1a1, x_ps3, x_ps4,
                y_a2s4, y_s4c4, y_c4s3, y_s3c3, y_c3a2, y_ps1, y_ps2]
preloads:
  drive_preload: 60.0     # f_o1, N: drive limits |f_e| < 2 f_o1 = 120 N (7.34, l_11 = l_13)
  assist_preload: 30.0    # f_o2, N: assist limits |f_e| < 4 f_o2 = 120 N (7.33)
masses:
  end_effector_mass: 0.5  # m_p, kg
  actuator_mass: 0.05     # m_a, each slider actuator A_i, kg
  slider_mass: 0.03       # m_s, each slider S_i with its pulley, kg
  connector_mass: 0.01    # m_c, each connector C_i, kg
cables:
  min_tension: 1.0        # f_min: below this a cable counts as slack, N
  max_tension: 200.0      # cable rating, N
  cable_stiffness: 2.0e4  # EA = k of Sec. 7.2, N: k_y = 8 EA/(l_12 + l_2) = 66.7 kN/m (7.39)
  cable_damping: 2.5      # c, axial damping per unit strain rate, N s (span: c/L; about 2 % of critical for the axial mode of the end-effector)
actuators:
  max_actuator_force: 100.0  # N (|f_a| = |f_e| statically, 7.13)
  servo_kp: 1.0e6           # N/m: far stiffer than the cables, which set the robot's stiffness
  servo_kv: 180.0           # N s/m: under 2 m_slider / timestep (stable while the force saturates), zeta ~ 0.4-0.6 on kp
  # travel: [-0.25, 0.25]  # slider range, m (or one [low, high] per slider); default: the range the
  #                              footprint needs: the sliders' edges [-s, s]
simulation:
  gravity: false          # the mechanism works in a horizontal plane
  timestep: 0.0005        # s: stable with the stiff servo and the light carriages (Simulator.notes)
