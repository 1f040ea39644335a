"""pytest plugin (``pytest11`` entry point ``cableloop``): fixtures that start the cableloop suite
in-process on a fresh ROS domain, for launch-free integration tests. Fixtures are defined in
:mod:`cableloop_ros.testing`; importing here must stay cheap (no rclpy at collection time)."""
