"""State observers: estimate unmeasured rates from measured positions and the applied input; the
observer node's ``kind`` selects one by its name in the entry-point group
``robotctl_ros.observers``."""
from __future__ import annotations

from robotctl_ros.observers.base import (
    OBSERVERS,
    Observer,
    ObserverNodeParams,
    parse_observer_node,
)

__all__ = ["OBSERVERS", "Observer", "ObserverNodeParams", "parse_observer_node"]
