"""Rigid-body models (kinematics and dynamics) shared by plants and controllers."""
