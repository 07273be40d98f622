"""Building blocks of the control laws: switching functions, fuzzy systems, RBF networks,
impedance trajectories and linear-quadratic regulators."""
