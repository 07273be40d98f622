"""What a sweep varies and the values of each run.

``--vary KEY=DIST`` with KEY a dotted scenario key (``plant_sim.plant.model.m``), optionally
one element of a vector (``...m[0]``), and DIST one of

- ``uniform(a,b)``: a value drawn uniformly in [a, b);
- ``normal(mu,sigma)``: a Gaussian draw;
- ``scale(a,b)``: the scenario's value (a whole vector, or the element) times one factor drawn
  uniformly in [a, b) (the table records the factor); ``scale(a,b,k)``: times k factors evenly
  from a to b (a grid);
- ``randint(a,b)``: an integer in [a, b] (seeds);
- ``grid(a,b,k)``: k values evenly from a to b; the grids of a sweep form a full factorial.

A sweep of grids G_1..G_m and ``--n N`` has N × |G_1| × .. × |G_m| runs. Run r draws its random
values from ``numpy.random.default_rng([seed, r])`` in the order the ``--vary`` options are
given, so a run's values depend only on the seed and r, not on which worker runs it or when.
"""
from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from robotctl_ros.params import ParameterError
from robotctl_ros.scenario import Scenario, with_values

_VARY = re.compile(r"^\s*([A-Za-z_][\w.]*?)(?:\[(\d+)\])?\s*=\s*(\w+)\s*\((.*)\)\s*$")
_ARGS = {"uniform": (2,), "normal": (2,), "scale": (2, 3), "randint": (2,), "grid": (3,)}


@dataclass(frozen=True)
class Vary:
    """One ``--vary``: the scenario key, the element (or None: the whole value), the
    distribution and its arguments."""

    key: str
    index: int | None
    kind: str
    args: tuple[float, ...]

    @property
    def is_grid(self) -> bool:
        return len(self.args) == 3

    @property
    def column(self) -> str:
        """The table column of the sampled value (the factor for ``scale``)."""
        name = self.key if self.index is None else f"{self.key}[{self.index}]"
        return f"{name}:scale" if self.kind == "scale" else name

    def grid(self) -> np.ndarray:
        a, b, k = self.args
        return np.linspace(a, b, int(k))


def parse_vary(text: str) -> Vary:
    """A ``--vary`` option, or a ParameterError naming it and saying what is wrong."""
    m = _VARY.match(text)
    if not m:
        raise ParameterError("--vary", f"'{text}': expected KEY=DIST(ARGS), e.g. "
                             f"plant_sim.plant.model.m[0]=uniform(0.8,1.2)")
    key, index, kind, raw = m.groups()
    if kind not in _ARGS:
        raise ParameterError("--vary", f"'{text}': unknown distribution '{kind}' (one of "
                             f"{', '.join(_ARGS)})")
    try:
        args = tuple(float(a) for a in raw.split(",")) if raw.strip() else ()
    except ValueError:
        raise ParameterError("--vary", f"'{text}': arguments must be numbers") from None
    if len(args) not in _ARGS[kind] or not all(math.isfinite(a) for a in args):
        counts = " or ".join(str(c) for c in _ARGS[kind])
        raise ParameterError("--vary", f"'{text}': {kind} takes {counts} finite numbers")
    lo, hi = args[0], args[1]
    if kind in ("uniform", "scale") and len(args) == 2 and not lo < hi:
        raise ParameterError("--vary", f"'{text}': needs a < b")
    if kind == "normal" and not hi >= 0:
        raise ParameterError("--vary", f"'{text}': sigma must be >= 0")
    if kind == "randint" and not (lo == int(lo) and hi == int(hi) and lo <= hi):
        raise ParameterError("--vary", f"'{text}': needs integers a <= b")
    if len(args) == 3 and not (args[2] == int(args[2]) and args[2] >= 1):
        raise ParameterError("--vary", f"'{text}': k must be an integer >= 1")
    return Vary(key, None if index is None else int(index), kind, args)


@dataclass(frozen=True)
class Plan:
    """A sweep's runs: the base scenario, what varies, replicates per grid point, seed."""

    scenario: Scenario
    varies: tuple[Vary, ...]
    n: int
    seed: int

    def __post_init__(self):
        keys = [(v.key, v.index) for v in self.varies]
        dup = next((k for k in keys if keys.count(k) > 1), None)
        if dup is not None:
            raise ParameterError("--vary", f"{dup[0]} is varied twice")
        if self.n < 1:
            raise ParameterError("--n", f"must be >= 1, got {self.n}")
        for v in self.varies:
            if v.index is not None or v.kind == "scale":
                self.nominal(v)         # refuse a key without a value to index or scale

    @property
    def grids(self) -> list[Vary]:
        return [v for v in self.varies if v.is_grid]

    @property
    def runs(self) -> int:
        return self.n * math.prod(int(v.args[2]) for v in self.grids)

    def nominal(self, v: Vary) -> Any:
        node, _, rest = v.key.partition(".")
        value = self.scenario.nodes.get(node, {}).get(rest)
        if value is None:
            raise ParameterError(v.key, "not set in the scenario: give it a value there to "
                                 "index or scale it")
        if isinstance(value, list):
            value = tuple(value)
        if v.index is not None:
            if not isinstance(value, tuple) or v.index >= len(value):
                size = len(value) if isinstance(value, tuple) else "a scalar"
                raise ParameterError(f"{v.key}[{v.index}]", f"index out of range ({size})")
        return value

    def sampled(self, run: int) -> dict[str, float]:
        """Run ``run``'s sampled values by table column."""
        if not 0 <= run < self.runs:
            raise IndexError(run)
        grids = self.grids
        point = run // self.n
        sizes = [int(g.args[2]) for g in grids]
        combo = next(itertools.islice(itertools.product(*(range(s) for s in sizes)), point,
                                      None)) if grids else ()
        at = dict(zip((g.column for g in grids), combo, strict=True))
        rng = np.random.default_rng([self.seed, run])
        out: dict[str, float] = {}
        for v in self.varies:
            a, b = v.args[0], v.args[1]
            if v.is_grid:
                out[v.column] = float(v.grid()[at[v.column]])
            elif v.kind in ("uniform", "scale"):
                out[v.column] = float(rng.uniform(a, b))
            elif v.kind == "normal":
                out[v.column] = float(rng.normal(a, b))
            else:
                out[v.column] = int(rng.integers(int(a), int(b), endpoint=True))
        return out

    def values(self, run: int) -> dict[str, Any]:
        """Run ``run``'s scenario overrides (``node.key`` -> value)."""
        sampled = self.sampled(run)
        out: dict[str, Any] = {}
        for v in self.varies:
            x = sampled[v.column]
            if v.index is None and v.kind != "scale":
                out[v.key] = x
                continue
            current = out.get(v.key, self.nominal(v))
            if v.index is None:                     # scale a scalar or a whole vector
                out[v.key] = (tuple(c * x for c in current) if isinstance(current, tuple)
                              else current * x)
            else:
                new = current[v.index] * x if v.kind == "scale" else x
                out[v.key] = tuple(new if i == v.index else c for i, c in enumerate(current))
        return out

    def scenario_of(self, run: int) -> Scenario:
        """Run ``run``'s validated scenario; a ParameterError names the run, key and value."""
        values = self.values(run)
        try:
            return with_values(self.scenario, values)
        except ParameterError as err:
            raise ParameterError(err.key, f"{err.problem} (run {run}: "
                                 f"{self.sampled(run)})") from None
