"""The interface of a model: what a plant integrates and what a controller may assume as its
nominal model (``nominal.kind``; its values may differ from the plant's true ones)."""
from __future__ import annotations

from typing import ClassVar

import numpy as np


class Model:
    """Base of the models. ``Params`` is the schema of the values, ``n`` the coordinates (joints
    and, for a flexible arm, modes); :meth:`pack` the values as the kernels read them. A law
    that needs a model declares the class it needs (``ControlLaw.model_type``): this base for
    any model, or a subclass for a law that reads a particular arm's kinematics."""

    kind: ClassVar[str]
    Params: ClassVar[type]
    n: int

    def __init__(self, p) -> None:
        self.p = p

    def pack(self) -> np.ndarray:
        """The packed parameters of the model's kernels."""
        raise NotImplementedError
