"""ROS 2 adapters: the only modules (with plant_sim.node) that import rclpy or message types."""
