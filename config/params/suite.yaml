# ROS 2 parameters of the cableloop suite (rcl parameter-file format). Every node reads the
# '/**' block; node blocks add their own parameters. The mechanism and its overrides (contract
# section 1: preload, stiffness, min_tension, timestep, servo_kp, ...) belong in '/**', so that
# every node runs the same robot; 'cableloop run --mechanism/--set' take precedence over them.
# They are read-only once a node runs. Every other parameter below can also be changed while the
# node runs (rcl parameter services) and takes effect at once. Unknown node blocks or keys, and
# values of the wrong type, are errors naming this file and the key.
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
    max_payload: 10000.0        # N: a larger expected payload is refused
    frame_id: world
    cycle_source: state         # state (on the driver's joint-state stamps) | timer | external (the suite); read-only

cableloop_driver:
  ros__parameters:
    publish_rate: 250.0         # Hz of simulation time: state topics and /clock
    marker_rate: 30.0           # Hz of simulation time
    real_time_factor: 1.0       # realtime mode
    max_disturbance: 10000.0    # N: a larger disturbance is refused (it would only make the physics diverge)

cableloop_monitor:
  ros__parameters:
    rate: 10.0                  # Hz, wall clock
    slack_threshold: -1.0       # N; negative = half the mechanism's min_tension
    slack_release: -1.0         # N; negative = the mechanism's min_tension (taut again above it)
    slack_debounce: 0.01        # s of simulation time below the threshold before "slack" (and above the release before "taut")
    tracking_warn: 0.005        # m
    tracking_error: 0.02        # m
    clear_after: 0.1            # s back under the limit before tracking / cable tension clear
    # driver_timeout: 0.5       # s of wall clock without state -> STALE (default 0.5; lock-step suites 5.0 unless set)
    workspace_period: 0.02      # s of simulation time between workspace checks of the measured pose
    mechanism_timeout: 5.0      # s of wall clock: a node not heard from is forgotten
