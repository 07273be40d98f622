"""plant_sim: the simulated world (true dynamics, friction, disturbance, faults, integration).

Pure numpy and numba, no ROS: it stands on the shared core of :mod:`robotctl_ros` (parameters,
registry, models, kernels) and is driven by the plant node
(:mod:`robotctl_ros.nodes.plant_node`), the offline runner and the in-process loop.
"""
