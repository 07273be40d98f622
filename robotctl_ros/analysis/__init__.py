"""Offline analysis of recorded runs (no ROS): metrics now, bags and figures build on it."""
