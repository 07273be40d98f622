"""Rigid-body models (kinematics and dynamics) shared by plants and controllers.

A controller's ``nominal.kind`` selects the model it assumes (its values may differ from the
plant's true ones); laws and references that need a model receive this one.
"""
from __future__ import annotations

from robotctl_ros.models.planar3 import Planar3Model
from robotctl_ros.models.puma560 import Puma560Model
from robotctl_ros.models.scara import ScaraModel
from robotctl_ros.models.two_link_flexible import TwoLinkFlexibleModel
from robotctl_ros.registry import Registry

MODELS: Registry = Registry("model")
MODELS.register("scara")(ScaraModel)
MODELS.register("planar3")(Planar3Model)
MODELS.register("puma560")(Puma560Model)
MODELS.register("two_link_flexible")(TwoLinkFlexibleModel)
