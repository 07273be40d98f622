"""Packed parameters, declared once: a kernel's flat parameter vector ``p`` as named fields
(the papers' symbols, with their units), from which the owning class packs ``p`` and from
which the kernel finds each field (the parameters' counterpart of the law state's
:class:`~robotctl_ros.control.state.StateLayout`).

Three forms, chosen by the sizes:

- **fixed** (every size an int: one arm's model, a task-space law): the fields follow each
  other from 0; the kernel reads field ``lam`` at the generated constant
  ``offsets.lam`` (:attr:`ParamLayout.offsets`);
- **per joint** (sizes ints and ``"joint"``, the last field perhaps ``"any"``: a joint-space
  law, the safety layer): the fields follow each other from 0 and field ``lam`` of an
  n-joint ``p`` starts at ``base.lam + per_joint.lam * n``, generated constants
  (:attr:`ParamLayout.base`, :attr:`ParamLayout.per_joint`) and the joint count the kernel
  has from its state (a last ``"any"`` field runs to the end of ``p``);
- **sized at packing** (a size ``"any"``: tables, nested models): ``p`` starts with a header
  of offsets, ``p[i]`` where field ``i`` starts and ``p[len(fields)]`` where the last one
  ends, so that ``p[int(p[i]):int(p[i + 1])]`` is field ``i`` whatever the sizes. The kernel
  names a field by its header index, a constant of :attr:`ParamLayout.at`
  (``p[int(p[F.lam]) + j]``, or :func:`field` and :func:`scalar`); the fields up to the
  first not of a fixed size start at constants (:attr:`ParamLayout.lead`) the kernel reads without
  the header; counts (centres, sets) are the sizes of the fields they size (:func:`size`),
  not packed beside them.

Every form's offsets come from the declaration alone, written by :meth:`ParamLayout.pack`
and read through the generated constants, so a kernel cannot read a field at another field's
offset. (The first two forms are arithmetic the compiler folds; in the closed loop they
measured faster than header reads, which is why the header is kept for what needs it.)

A nested layout (a law's nominal model, a plant's model) is one field holding the other's
packed vector, header included; a kernel passes ``field(p, F.model)`` (or the field's start)
on to the model's kernels, whose offsets are relative to that field's start.
"""
from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numba import njit


@dataclass(frozen=True)
class ParamField:
    """One field of ``p``: ``size`` entries (an int, ``"joint"``: one per joint, or ``"any"``:
    as many as the packed value has, e.g. a table whose size another field's sets), and what
    it is, with its unit; ``nested``: the layout of the packed vector the field holds (a
    model, a tuner), if it holds one."""
    name: str
    size: int | Literal["joint", "any"]
    doc: str
    nested: ParamLayout | None = None

    def __post_init__(self) -> None:
        if self.size not in ("joint", "any") and not (isinstance(self.size, int)
                                                      and self.size >= 0):
            raise TypeError(f"parameter field '{self.name}': size must be an int >= 0, "
                            f"'joint' or 'any', got {self.size!r}")


class ParamLayout:
    """The fields of a packed parameter vector, in order (``name`` says whose: it heads the
    errors)."""

    def __init__(self, name: str, *fields: ParamField) -> None:
        self.name = name
        self.fields = fields
        self.names = tuple(f.name for f in fields)
        twice = sorted({n for n in self.names if self.names.count(n) > 1})
        if twice:
            raise TypeError(f"{name}: parameter fields named twice: {twice}")
        #: every size known: no header, the fields at constant offsets
        self.fixed = all(isinstance(f.size, int) for f in fields)
        #: sizes ints and per joint (the last one perhaps "any"): no header, offsets
        #: base + per_joint · n
        self.per_joint_form = not self.fixed and all(f.size != "any" for f in fields[:-1])
        tail = self.per_joint_form and fields[-1].size == "any"
        self.header = 0
        if self.fixed:
            starts = np.cumsum([0] + [f.size for f in fields])
            #: where each field starts (fixed form; numba reads these as constants)
            self.offsets = namedtuple(f"{name}_offsets", self.names)(*map(int, starts[:-1]))
            #: entries of p (fixed form)
            self.size = int(starts[-1])
        elif self.per_joint_form:
            fixed = np.cumsum([0] + [f.size if isinstance(f.size, int) else 0 for f in fields])
            joint = np.cumsum([0] + [int(f.size == "joint") for f in fields])
            #: field i of an n-joint p starts at base[i] + per_joint[i] * n (per-joint form)
            self.base = namedtuple(f"{name}_base", self.names)(*map(int, fixed[:-1]))
            self.per_joint = namedtuple(f"{name}_per_joint", self.names)(*map(int, joint[:-1]))
            self._fixed_entries, self._joint_fields = int(fixed[-1]), int(joint[-1])
            self._tail = tail
        else:
            #: the header index of each field, by name (numba reads it as a constant)
            self.at = namedtuple(f"{name}_at", self.names)(*range(len(fields)))
            self.header = len(fields) + 1
            sized = next(i for i, f in enumerate(fields) if not isinstance(f.size, int))
            lead = fields[:sized + 1]
            starts = np.cumsum([self.header] + [f.size for f in lead[:-1]])
            #: where the fields up to the first not of a fixed size start: constants, read
            #: without the header
            self.lead = namedtuple(f"{name}_lead", [f.name for f in lead])(*map(int, starts))

    def pack(self, n_joints: int | None = None, **values) -> np.ndarray:
        """``p`` from every field's value (a scalar for size 1; sizes checked against the
        declaration, ``"joint"`` against ``n_joints``)."""
        missing = [n for n in self.names if n not in values]
        unknown = sorted(set(values) - set(self.names))
        if missing or unknown:
            raise TypeError(f"{self.name}: " + "; ".join(
                part for part in (missing and f"fields not given: {missing}",
                                  unknown and f"not fields: {unknown}") if part))
        parts = []
        for f in self.fields:
            v = np.asarray(values[f.name], dtype=float).ravel()
            want = n_joints if f.size == "joint" else f.size
            if want is None:
                raise TypeError(f"{self.name}: field '{f.name}' has one entry per joint: "
                                f"give n_joints")
            if want != "any" and v.size != want:
                raise ValueError(f"{self.name}: field '{f.name}' needs {want} values, got "
                                 f"{v.size}")
            if f.nested is not None and v.size:
                f.nested.slices(v)       # (a packed vector of its layout, or the error)
            parts.append(v)
        if self.header == 0:
            return np.concatenate([np.zeros(0), *parts])
        ends = np.cumsum([0] + [v.size for v in parts]) + self.header
        return np.concatenate([ends.astype(float), *parts])

    def slices(self, p: np.ndarray, n_joints: int | None = None) -> dict[str, slice]:
        """Where each field lies in the packed ``p`` (read from its header, or from its
        size and ``n_joints`` (needed where a last field of any size follows per-joint ones),
        checked)."""
        p = np.asarray(p)
        if self.fixed:
            if p.shape != (self.size,):
                raise ValueError(f"{self.name}: {self.size} packed values expected, got shape "
                                 f"{p.shape}")
            return {f.name: slice(o, o + f.size) for f, o in zip(self.fields, self.offsets,
                                                                   strict=True)}
        if self.per_joint_form:
            if self._tail and n_joints is None:
                raise TypeError(f"{self.name}: its last field '{self.names[-1]}' has any "
                                f"size: give n_joints to find the fields")
            n, extra = ((n_joints, 0) if self._tail else
                        divmod(p.size - self._fixed_entries, self._joint_fields))
            if p.ndim != 1 or n < 0 or extra or (
                    self._fixed_entries + self._joint_fields * n > p.size):
                raise ValueError(f"{self.name}: not a packed vector of this layout (shape "
                                 f"{p.shape}: {self._fixed_entries} entries and "
                                 f"{self._joint_fields} per joint expected)")
            starts = [b + j * n for b, j in zip(self.base, self.per_joint, strict=True)]
            return {name: slice(a, b) for name, a, b in zip(self.names, starts,
                                                            [*starts[1:], p.size], strict=True)}
        if p.ndim != 1 or p.size < self.header:
            raise ValueError(f"{self.name}: not a packed vector of this layout (shape "
                             f"{p.shape}, its header alone has {self.header} entries)")
        ends = p[:self.header]
        if (ends[0] != self.header or np.any(np.diff(ends) < 0) or ends[-1] != p.size
                or np.any(ends != np.rint(ends))):
            raise ValueError(f"{self.name}: the header {ends.tolist()} does not describe a "
                             f"packed vector of {p.size} entries of this layout")
        return {name: slice(int(ends[i]), int(ends[i + 1])) for i, name in enumerate(self.names)}

    def view(self, p: np.ndarray, n_joints: int | None = None) -> dict[str, np.ndarray]:
        """The fields of ``p`` by name (views: writing one writes p)."""
        return {name: p[s] for name, s in self.slices(p, n_joints).items()}


@njit(cache=True, inline="always")
def field(p, i):
    """Field ``i`` of the packed ``p`` (a view)."""
    return p[int(p[i]):int(p[i + 1])]


@njit(cache=True, inline="always")
def scalar(p, i):
    """The first (a scalar field's only) entry of field ``i``."""
    return p[int(p[i])]


@njit(cache=True, inline="always")
def size(p, i):
    """Entries of field ``i``."""
    return int(p[i + 1]) - int(p[i])
