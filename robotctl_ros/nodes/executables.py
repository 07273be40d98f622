"""One executable per law (``ros2 run robotctl_ros <law>``), all over the generic node;
and the recorder. Each law's ``main`` is the generic controller node dedicated to it."""
from __future__ import annotations

from functools import partial

from robotctl_ros.nodes.controller_node import ControllerNode
from robotctl_ros.nodes.recorder_node import RecorderNode
from robotctl_ros.nodes.spin import run_node


def law_main(kind: str):
    """The ``main(args)`` of the controller node that runs law ``kind``."""
    def main(args=None) -> None:
        run_node(partial(ControllerNode, kind), args)
    main.__name__ = kind
    main.__doc__ = f"ros2 run robotctl_ros {kind}: the controller node with law '{kind}'."
    return main


rbfnn_fuzzy_smc = law_main("rbfnn_fuzzy_smc")
smc = law_main("smc")
ismc = law_main("ismc")
afismc = law_main("afismc")
absmc_qf = law_main("absmc_qf")
absmc_blf = law_main("absmc_blf")
pd = law_main("pd")
fs_impedance = law_main("fs_impedance")
voltage_impedance = law_main("voltage_impedance")
flexible_impedance = law_main("flexible_impedance")
rigid_impedance = law_main("rigid_impedance")


def recorder(args=None) -> None:
    run_node(RecorderNode, args, graceful=True)
