rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 4723013990
  starting_time:
    nanoseconds_since_epoch: 1797165738777267266
  message_count: 8955
  topics_with_message_count:
    - topic_metadata:
        name: /clock
        type: rosgraph_msgs/msg/Clock
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: best_effort
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
      message_count: 1139
    - topic_metadata:
        name: /cableloop/target
        type: geometry_msgs/msg/PointStamped
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897
      message_count: 1052
    - topic_metadata:
        name: /cableloop/slider_setpoints
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
      message_count: 1052
    - topic_metadata:
        name: /cableloop/tension_estimates
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
      message_count: 1052
    - topic_metadata:
        name: /cableloop/spring_estimates
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
      message_count: 1052
    - topic_metadata:
        name: /cableloop/joint_states
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
      message_count: 1139
    - topic_metadata:
        name: /cableloop/cable_tensions
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
      message_count: 1139
    - topic_metadata:
        name: /cableloop/ee_position
        type: geometry_msgs/msg/PointStamped
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897
      message_count: 1139
    - topic_metadata:
        name: /cableloop/markers
        type: visualization_msgs/msg/MarkerArray
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf
      message_count: 142
    - topic_metadata:
        name: /diagnostics
        type: diagnostic_msgs/msg/DiagnosticArray
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
      message_count: 46
    - topic_metadata:
        name: /cableloop/goal
        type: geometry_msgs/msg/PointStamped
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897
      message_count: 3
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
    - spatial_symmetric_sample_0.mcap
  files:
    - path: spatial_symmetric_sample_0.mcap
      starting_time:
        nanoseconds_since_epoch: 1797165738777267266
      duration:
        nanoseconds: 4723013990
      message_count: 8955
  custom_data:
    cableloop.mechanism: spatial_symmetric
    cableloop.mechanism_config: |-
      mechanism: spatial_symmetric
      family: spatial_spring_loaded_symmetric
      description: Spatial 3-DOF spring-loaded cable-loop mechanism, symmetric compliance
        (ch. 4)
      masses:
        end_effector_mass: 0.5
        actuator_mass: 0.05
        carriage_mass: 0.005
      cables:
        min_tension: 1.0
        max_tension: 100.0
        cable_stiffness: 20000.0
        cable_damping: 50.0
      actuators:
        max_actuator_force: 40.0
        servo_kp: 2000.0
        servo_kv: 40.0
      simulation:
        gravity: false
        timestep: 0.001
      geometry:
        circumradius: 0.3
      springs:
        preload: 40.0
        stiffness: 0.0
    cableloop.parameters: '{}'
    cableloop.overrides: '{}'
    cableloop.mode: realtime
    cableloop.params_file: |
      # ROS 2 parameters of the cableloop suite (rcl parameter-file format). Every node reads the
      # '/**' block; node blocks override it. Mechanism overrides (contract section 1) may be set here
      # too, e.g. 'preload: 30.0' under '/**'.
      /**:
        ros__parameters:
          mechanism: planar_symmetric   # name in config/mechanisms/ or a path to a YAML file

      cableloop_kinematics:
        ros__parameters:
          rate: 250.0                 # Hz, cycles on simulation time
          max_velocity: 0.2           # m/s of the reference
          max_acceleration: 1.0       # m/s^2 of the reference
          min_tension: -1.0           # N kept in every cable; negative = the mechanism's min_tension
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
    cableloop.goal_source: bags/samples/goals_spatial.csv
    cableloop.command: .venv/bin/cableloop run --mechanism spatial_symmetric --goals
      bags/samples/goals_spatial.csv --duration 4.2 --bag bags/samples --run-id spatial_symmetric_sample
      --domain-id 93
    cableloop.software_version: 0.1.0
    cableloop.run_id: spatial_symmetric_sample
    cableloop.status: closed
  ros_distro: jazzy
