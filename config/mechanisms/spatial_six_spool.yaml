# Conventional spatial cable-spool mechanism of ch. 5 (Fig. 5.3): six winches on the octahedron
# vertices of spatial_symmetric.
mechanism: spatial_six_spool
family: spatial_spool
description: Spatial 3-DOF mechanism with 6 cable spools (ch. 5 comparison)
geometry:
  circumradius: 0.3
masses:
  end_effector_mass: 0.5
  actuator_mass: 0.05
cables:
  min_tension: 1.0
  max_tension: 20.0
  # tension_distribution: reference  # minimum_norm | closed_form | reference (default: the admissible
  #                                    tensions closest to tension_reference; see README)
  # tension_reference: 10.5  # t_m, N; default: the middle of [min_tension, max_tension]
  cable_stiffness: 2.0e4
  cable_damping: 2.5      # c, axial damping per unit strain rate, N s (span: c/L; about 2 % of critical for the axial mode of the end-effector)
actuators:
  max_actuator_force: 40.0
  servo_kp: 1.0e5           # N/m: stiffer than the cables, which set the robot's stiffness; a redundantly actuated
                             # robot held this stiffly keeps the internal tension its set-points imply, so the
                             # kinematics node adds each cable's stretch at its planned tension (stretch_compensation)
  servo_kv: 60.0             # N s/m: zeta ~ 0.4 on kp, and kv h / m_actuator < 2 (stable while the force saturates)
simulation:
  gravity: false
  timestep: 0.001         # s
