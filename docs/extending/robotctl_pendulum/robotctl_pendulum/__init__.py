"""Example plugins for robotctl_ros (docs/extending.md): ``plant.kind: pendulum``,
``law.kind: pid``, ``reference.kind: min_jerk``, and the scenario ``pendulum_pid.yaml``."""
