"""cableloop_ros: the ROS 2 node suite, recorder and command line of cableloop."""
