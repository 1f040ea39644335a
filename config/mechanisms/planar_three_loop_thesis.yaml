# The example geometry of thesis Sec. 2.7 (Fig. 2.4) for the 3-loop mechanism of ch. 2: pulleys by
# pairs at the vertices [-6,0], [6,0], [0,6 sqrt3] of an equilateral triangle of side 12 (the
# thesis's units), loop i along edge i, sliders on the outward normals through the edge midpoints.
# Used by the ch. 2 analyses; the desk-sized robot is planar_three_loop.
mechanism: planar_three_loop_thesis
family: planar_three_loop
description: The thesis's example geometry of the 3-loop mechanism (Sec. 2.7, Fig. 2.4), triangle of side 12 m
geometry:
  pulleys:                 # pairs at the vertices [-6,0], [6,0], [0,6 sqrt3] (Sec. 2.7), m
    - [[-6.0, 0.0], [6.0, 0.0]]
    - [[6.0, 0.0], [0.0, 10.392304845413264]]
    - [[0.0, 10.392304845413264], [-6.0, 0.0]]
  guide_origins:           # R_i, midpoints of the edges
    - [0.0, 0.0]
    - [3.0, 5.196152422706632]
    - [-3.0, 5.196152422706632]
  guide_directions:        # s_i, outward normals of the edges
    - [0.0, -1.0]
    - [0.8660254037844387, 0.5]
    - [-0.8660254037844387, 0.5]
  home: [0.0, 3.464101615137755]   # the centroid
  home_extensions: [10.0, 10.0, 10.0]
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
simulation:
  gravity: false           # horizontal plane
  timestep: 0.001         # s
