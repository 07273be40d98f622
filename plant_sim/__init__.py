"""plant_sim: the simulated world (true dynamics, friction, disturbance, integration).

Only :mod:`plant_sim.node` imports ROS; everything else is pure numpy.
"""
