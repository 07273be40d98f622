"""State observers: estimate unmeasured rates from measured positions and the applied input."""
