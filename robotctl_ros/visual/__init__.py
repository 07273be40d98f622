"""Drawing the arm: robot markers and the live view."""
