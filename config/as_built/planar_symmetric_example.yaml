# An example of a planar_symmetric robot as built (issue 11 section 4): how one bench robot
# differs from its drawing. Used by `cableloop run --as-built` and the README figure
# "Simulating the robot you built"; the controller keeps the nominal model.
#
# Every key is a deviation relative to config/mechanisms/planar_symmetric.yaml: pulley_offsets
# are added to the drawn pulley positions; every other key replaces the nominal value.
mechanism: planar_symmetric
description: Example bench robot (8 mm pulleys a few mm off, softer line, weaker spring, noisy sensors)
pulley_offsets:            # m, [dx, dy] from the drawn corners A1 = (0.25, -0.25) ...
  A1: [0.003, -0.002]
  B1: [-0.001, 0.0025]
  A2: [0.0, 0.0015]
  B2: [-0.002, -0.001]
pulley_radius: 0.008       # m: real pulleys (drawing: point pulleys, r = 0); fixed, axes normal to the plane
cable_stiffness: 1.6e4     # EA, N: the line as measured (drawing: 2.0e4)
preload: 37.0              # f_o, N: the spring as delivered (drawing: 40)
stiffness: 44.0            # k, N/m (drawing: 40)
end_effector_mass: 0.56    # m_p, kg, with its fixings (drawing: 0.5)
servo_kp: 5.0e5            # N/m: the drive's tuned gain (drawing: 1e6)
encoder_noise: 2.0e-6      # m, std of each slider/carriage reading
encoder_resolution: 1.0e-6 # m per count
load_cell_noise: 0.05      # N
load_cell_bias: 0.2        # N
sensor_seed: 7
