"""One executable per law (``ros2 run robotctl_ros <law>``), all over the generic node;
and the recorder."""
from __future__ import annotations

from functools import partial

from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.nodes.recorder_node import RecorderNode
from robotctl_ros.nodes.spin import run_node


def rbfnn_fuzzy_smc(args=None) -> None:
    run_node(partial(ControllerNode, "rbfnn_fuzzy_smc"), args)


def smc(args=None) -> None:
    run_node(partial(ControllerNode, "smc"), args)


def ismc(args=None) -> None:
    run_node(partial(ControllerNode, "ismc"), args)


def afismc(args=None) -> None:
    run_node(partial(ControllerNode, "afismc"), args)


def absmc_qf(args=None) -> None:
    run_node(partial(ControllerNode, "absmc_qf"), args)


def absmc_blf(args=None) -> None:
    run_node(partial(ControllerNode, "absmc_blf"), args)


def pd(args=None) -> None:
    run_node(partial(ControllerNode, "pd"), args)


def recorder(args=None) -> None:
    run_node(RecorderNode, args, graceful=True)
