"""rosbag2 (MCAP) bags of runs: writing, reading back into arrays, recovery (pure, no rclpy).

Bags are directories with ``metadata.yaml`` + ``<name>.mcap`` (rosbag2 metadata version 8,
storage ``mcap``) written with ``rosbags``, so ``ros2 bag``, Foxglove and PlotJuggler open them.
"""
