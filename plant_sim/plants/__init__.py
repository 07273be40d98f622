"""Plant registry: a scenario's ``plant.kind`` selects one of these classes."""
from __future__ import annotations

from plant_sim.plants import flexible, puma, rigid, two_link_flexible  # noqa: F401
from plant_sim.plants.base import PLANTS, Plant

__all__ = ["PLANTS", "Plant"]
