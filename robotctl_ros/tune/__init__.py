"""``robotctl tune``: gains found by an optimiser over the compiled loop, robust over the
sweep's variants of the plant (docs/tuning.md)."""
