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
  cable_stiffness: 2.0e4
  cable_damping: 2.5      # c, axial damping per unit strain rate, N s (span: c/L; about 2 % of critical for the axial mode of the end-effector)
actuators:
  max_actuator_force: 40.0
  servo_kp: 1.0e6           # N/m: far stiffer than the cables, which set the robot's stiffness
  servo_kv: 180.0           # N s/m: under 2 m_slider / timestep (stable while the force saturates), zeta ~ 0.4-0.6 on kp
simulation:
  gravity: false
  timestep: 0.0005        # s: stable with the stiff servo and the light carriages (Simulator.notes)
