# ROS 2 parameters of the cableloop suite (rcl parameter-file format). Every node reads the
# '/**' block; node blocks add their own parameters. The mechanism and its overrides (contract
# section 1: preload, stiffness, min_tension, ...) belong in '/**', so that every node runs the
# same robot; 'cableloop run --mechanism/--set' take precedence over them.
/**:
  ros__parameters:
    mechanism: planar_symmetric   # name in config/mechanisms/ or a path to a YAML file
    # preload: 30.0               # e.g. a mechanism override for every node

cableloop_kinematics:
  ros__parameters:
    rate: 250.0                 # Hz, cycles on simulation time
    max_velocity: 0.2           # m/s of the reference
    max_acceleration: 1.0       # m/s^2 of the reference
    out_of_workspace: reject    # reject | clamp (to the workspace boundary)
    teleop_timeout: 0.1         # s without /cableloop/goal_twist before teleop stops
    frame_id: world
    cycle_source: state         # state (on the driver's joint-state stamps) | timer | external (the suite)

cableloop_driver:
  ros__parameters:
    timestep: -1.0              # s; negative = the mechanism's simulation.timestep
    publish_rate: 250.0         # Hz of simulation time: state topics and /clock
    marker_rate: 30.0           # Hz of simulation time
    real_time_factor: 1.0       # realtime mode

cableloop_monitor:
  ros__parameters:
    rate: 10.0                  # Hz, wall clock
    slack_threshold: -1.0       # N; negative = half the mechanism's min_tension
    slack_debounce: 0.01        # s of simulation time below the threshold before "slack"
    tracking_warn: 0.005        # m
    tracking_error: 0.02        # m
    driver_timeout: 0.5         # s of wall clock without state -> STALE
    workspace_period: 0.02      # s of simulation time between workspace checks of the measured pose
