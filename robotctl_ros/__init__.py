"""robotctl_ros: control laws from papers, run offline, in lockstep over ROS 2, or in realtime."""
