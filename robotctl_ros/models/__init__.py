"""Models (kinematics and dynamics) shared by plants and controllers.

A controller's ``nominal.kind`` selects the model it assumes (its values may differ from the
plant's true ones); laws and references that need a model receive this one. The models are
declared in the entry-point group ``robotctl_ros.models`` (:mod:`robotctl_ros.registry`).
"""
from __future__ import annotations

from robotctl_ros.models.base import Model
from robotctl_ros.registry import Registry

MODELS: Registry[Model] = Registry("model", "models", Model)

__all__ = ["MODELS", "Model"]
