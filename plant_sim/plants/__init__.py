"""Plants: a scenario's ``plant.kind`` selects one, by its name in the entry-point group
``robotctl_ros.plants`` (:mod:`robotctl_ros.registry`)."""
from __future__ import annotations

from plant_sim.plants.base import PLANTS, Plant

__all__ = ["PLANTS", "Plant"]
