"""A user's hardware class for the in-process loop's tests: the toy arm, but each read takes
3 ms (an arm on a slow bus), so a 1 kHz loop misses every deadline."""
from __future__ import annotations

import time

from robotctl_ros.hardware.toy_arm import ToyArm


class SlowArm(ToyArm):
    def read(self, t_ns):
        time.sleep(0.003)
        return super().read(t_ns)
