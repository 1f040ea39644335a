# A campaign (cableloop campaign FILE): the default robot built with workshop tolerances. Where is
# it feasible with 95 % probability for a 4 N payload in any direction, what force capability can
# be counted on, and does a circle stay taut and on track? Each sample is an as-built description
# (cableloop_sim.as_built) drawn from these distributions; see cableloop_sim/campaign/spec.py.
mechanism: planar_symmetric
description: planar_symmetric with pulley, line and spring tolerances
seed: 2026
samples: 200
chunk: 20
variables:
  pulley_offsets:
    "*": {dist: normal, std: 0.002}        # every frame pulley, 2 mm per axis
  cable_stiffness: {dist: uniform, half_width: 4.0e3}   # EA 2e4 N +- 20 %
  preload: {dist: normal, std: 2.0}        # f_o 40 N, 5 %
  stiffness: {dist: normal, std: 4.0}      # k 40 N/m, 10 %
maps:
  grid: 41
  payload: [4.0, 4.0]
  probability: 0.95
  rf_quantiles: [0.05, 0.5]
trajectories:
  samples: 12
  runs:
    - circle: {speed: 0.12, laps: 1}
