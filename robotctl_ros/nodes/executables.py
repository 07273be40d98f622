"""The controller executables: ``controller`` (the generic controller node, any law by its
``law.kind`` parameter) and one per law (``ros2 run robotctl_ros <law>``: the same node
dedicated to that law, so ``law.kind`` may be left out), generated for every law of
:data:`robotctl_ros.control.LAWS`; and the recorder."""
from __future__ import annotations

from functools import partial

from robotctl_ros.control import LAWS
from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.nodes.recorder_node import RecorderNode
from robotctl_ros.nodes.spin import run_node


def controller(args=None) -> None:
    """ros2 run robotctl_ros controller: the controller node with the law ``law.kind`` names."""
    run_node(ControllerNode, args)


def law_main(kind: str):
    """The ``main(args)`` of the controller node that runs law ``kind``."""
    def main(args=None) -> None:
        run_node(partial(ControllerNode, kind), args)
    main.__name__ = kind
    main.__doc__ = f"ros2 run robotctl_ros {kind}: the controller node with law '{kind}'."
    return main


def __getattr__(name: str):
    """``<law>``: the ``main`` of law ``name``'s executable (the console scripts import it)."""
    if name in LAWS.names():
        return law_main(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def recorder(args=None) -> None:
    run_node(RecorderNode, args, graceful=True)
