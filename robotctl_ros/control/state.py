"""A law's state, typed: the flat array z that its kernel advances, declared as named blocks in
the kernel's order, each with its size and what it is (with its unit). The kernels keep the flat
array; :class:`StateLayout` names its parts (a view of a z by name, a z from named values), so
that the initial state, tests and tools read ``theta_hat`` instead of ``z[3:17]``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np


@dataclass(frozen=True)
class StateField:
    """One block of z: ``size`` entries (or ``"joint"``: one per joint), what they are."""
    name: str
    size: int | Literal["joint"]
    doc: str

    def __post_init__(self) -> None:
        if self.size != "joint" and not (isinstance(self.size, int) and self.size >= 0):
            raise TypeError(f"state field '{self.name}': size must be an int >= 0 or "
                            f"'joint', got {self.size!r}")


class StateLayout:
    """The blocks of a law's state z, in order. Sizes ``"joint"`` are resolved by
    :meth:`resolved` (the law's base does it with its number of joints)."""

    def __init__(self, *fields: StateField) -> None:
        self.fields = fields
        self.names = tuple(f.name for f in fields)
        twice = sorted({n for n in self.names if self.names.count(n) > 1})
        if twice:
            raise TypeError(f"state fields named twice: {twice}")
        # (the size and the blocks' slices once, where every size is known)
        self._slices: dict[str, slice] | None = None
        if all(f.size != "joint" for f in fields):
            at, self._slices = 0, {}
            for f in fields:
                self._slices[f.name] = slice(at, at + f.size)
                at += f.size
            self._size = at

    def resolved(self, n_joints: int) -> StateLayout:
        return StateLayout(*(StateField(f.name, n_joints if f.size == "joint" else f.size, f.doc)
                             for f in self.fields))

    @property
    def size(self) -> int:
        """Entries of z."""
        if self._slices is None:
            raise TypeError("the layout has per-joint sizes: resolve it for a number of joints")
        return self._size

    def view(self, z: np.ndarray) -> dict[str, np.ndarray]:
        """The blocks of ``z`` by name (views: writing one writes z)."""
        if np.shape(z) != (self.size,):
            raise ValueError(f"a law state of {self.size} entries "
                             f"({', '.join(self.names)}) was expected, got shape {np.shape(z)}")
        return {name: z[s] for name, s in self._slices.items()}

    def pack(self, **values) -> np.ndarray:
        """z from values by field name (a scalar fills its block; a field not given is zero)."""
        unknown = sorted(set(values) - set(self.names))
        if unknown:
            raise ValueError(f"{unknown}: not fields of this law state (it has "
                             f"{list(self.names)})")
        z = np.zeros(self.size)
        parts = self.view(z)
        for name, value in values.items():
            value = np.asarray(value, dtype=float)
            if value.ndim and value.size != parts[name].size:
                raise ValueError(f"state field '{name}': {parts[name].size} values expected, "
                                 f"got {value.size}")
            parts[name][:] = value.ravel() if value.ndim else value
        return z
