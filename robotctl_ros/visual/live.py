"""Live view parameters (the ``live_view`` node section), pure."""
from __future__ import annotations

from dataclasses import dataclass

from robotctl_ros.bag.contract import CONTRACT_TOPICS
from robotctl_ros.params import spec


@dataclass(frozen=True)
class LiveParams:
    host: str = spec("127.0.0.1", "address the Foxglove WebSocket server listens on (localhost "
                     "by default; 0.0.0.0 to serve other machines)")
    port: int = spec(8765, "its TCP port (0: any free port, logged)", low=0, high=65535)
    topics: tuple[str, ...] = spec(tuple(CONTRACT_TOPICS), "topics served (relative names "
                                   "resolve in the node's namespace)", min_size=1)
