# Redundantly actuated planar 3-loop cable-loop slider-driven mechanism (thesis ch. 2, Fig. 2.1).
#
# Reading of the thesis layout (it gives only "fixed pulleys located by pairs at [-6,0], [6,0],
# [0,6*sqrt(3)]", Sec. 2.7; the slider axes, R_i and L_i are not given):
# * the pulleys sit in pairs near the vertices V1, V2, V3 of an equilateral triangle, here of
#   side 0.6 m with its centroid at the origin (the contract's world frame);
# * loop i spans edge i = V_i V_{i+1}: A_i1 is 0.03 m from V_i along the edge, A_i2 0.03 m from
#   V_{i+1}, so the two pulleys of a pair are 0.03 m apart and the pulley polygon
#   A11 A12 A21 A22 A31 A32 (Sec. 2.8) is a hexagon (a triangle with its corners cut);
# * slider i runs outside the triangle, perpendicular to edge i (s_i perpendicular to A_i1A_i2,
#   which keeps the type-1 singularity of Eq. (2.8) at rho_i = 0, on the edge itself, Sec. 2.5):
#   its guide passes through the midpoint R_i of edge i and s_i is the outward normal, so rho_i
#   is the slider's distance from the edge and the IK branch is rho_i > 0;
# * the loop lengths L_i are not given directly: they follow from Eq. (2.2) at the home pose
#   P_o (the centroid) with the home extensions rho_i0, which also fix the IK branch.
#   rho_i0 = 0.5 m gives L_i = 1.778 m, long enough for every loop to close anywhere in the
#   hexagon (rho_i then stays between about 0.14 m and 0.56 m).
mechanism: planar_three_loop
family: planar_three_loop
description: Planar 2-DOF redundantly actuated 3-loop cable-loop slider mechanism (ch. 2)
geometry:
  pulleys:                 # [A_i1, A_i2] of loop i, m
    - [[-0.27, -0.1732051], [0.27, -0.1732051]]     # loop 1, edge V1V2 (bottom)
    - [[0.285, -0.1472243], [0.015, 0.3204294]]     # loop 2, edge V2V3 (right)
    - [[-0.015, 0.3204294], [-0.285, -0.1472243]]   # loop 3, edge V3V1 (left)
  guide_origins:           # R_i, midpoints of the edges, m
    - [0.0, -0.1732051]
    - [0.15, 0.0866025]
    - [-0.15, 0.0866025]
  guide_directions:        # s_i, outward normals of the edges
    - [0.0, -1.0]
    - [0.8660254, 0.5]
    - [-0.8660254, 0.5]
  home: [0.0, 0.0]         # P_o, the centroid, m
  home_extensions: [0.5, 0.5, 0.5]   # rho_i0, m
masses:
  end_effector_mass: 0.5   # m_p, kg
  actuator_mass: 0.1       # m_m, each slider, kg
cables:
  min_tension: 1.0         # f_min: the tension distribution keeps every loop at >= this, N
  max_tension: 100.0       # loop rating, N
  # tension_distribution: reference  # minimum_norm | closed_form | reference (default: the admissible
  #                                    tensions closest to tension_reference; see README)
  # tension_reference: 50.5  # t_m, N; default: the middle of [min_tension, max_tension]
  cable_stiffness: 2.0e4   # EA, N
  cable_damping: 2.5      # c, axial damping per unit strain rate, N s (span: c/L; about 2 % of critical for the axial mode of the end-effector)
actuators:
  max_actuator_force: 150.0  # N (f_B = -t_i s_i^T(v_i1 + v_i2), |s_i^T(v_i1 + v_i2)| < 2)
  servo_kp: 1.0e5           # N/m: stiffer than the cables, which set the robot's stiffness; a redundantly actuated
                             # robot held this stiffly keeps the internal tension its set-points imply, so the
                             # kinematics node adds each cable's stretch at its planned tension (stretch_compensation)
  servo_kv: 80.0             # N s/m: zeta ~ 0.4 on kp, and kv h / m_actuator < 2 (stable while the force saturates)
  # travel: [0.1756, 0.5645]  # slider range, m (or one [low, high] per slider); default: the range the
  #                              footprint needs, widened 2 %
simulation:
  gravity: false           # horizontal plane
  timestep: 0.001         # s
