"""One executable per law (``ros2 run robotctl_ros <law>``), all over the generic node."""
from __future__ import annotations

from functools import partial

from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.nodes.spin import run_node


def rbfnn_fuzzy_smc(args=None) -> None:
    run_node(partial(ControllerNode, "rbfnn_fuzzy_smc"), args)


def smc(args=None) -> None:
    run_node(partial(ControllerNode, "smc"), args)
