"""ROS 2 adapters: the only modules that import rclpy or message types (test_layers.py): the
generic plant node, the generic controller node, the observer, recorder, in-process loop,
telemetry, live-view and example-driver nodes."""
