"""Dynamic identification of a URDF arm from a recorded run: the joint torque regressor, the
base parameters, excitation design, the fit (docs/identification.md)."""
