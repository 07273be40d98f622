"""Classical RK4 with a zero-order-held input (the plants' integrator).

``advance(t, x, u, p, period, substeps, work, w, out)`` integrates ẋ = f(t, x, u) over
[t, t + period] in ``substeps`` equal steps with u held (a sampled controller's zero-order
hold) and writes x(t + period) to ``out``; ``work`` is the (5, len(x)) scratch of
:func:`work_array`. It is a template (:mod:`robotctl_ros.kernels.bind`): each plant binds its
derivative kernel ``derivative(t, x, u, p, w, out)`` (``w``: the plant's own scratch, its
``work_size`` entries) and gets its own compiled copy.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from robotctl_ros.kernels.bind import slot, template

#: the plant's ẋ = f(t, x, u, p, w, out)
derivative = slot("derivative", "(t, x, u, p, w, out)")


@njit(cache=True)
def rk4_combine(x, k1, k2, k3, k4, h, out):
    """out = x + h/6 (k1 + 2 (k2 + k3) + k4) (out may be x)."""
    c = h / 6.0
    for i in range(x.size):
        out[i] = x[i] + c * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


@njit(cache=True)
def axpy(x, a, k, out):
    """out = x + a k."""
    for i in range(x.size):
        out[i] = x[i] + a * k[i]


@njit(cache=True, inline="always")
def put(row, at, v, count):
    """row[at:at + count] = v[:count]; the offset after them."""
    for i in range(count):
        row[at + i] = v[i]
    return at + count


@njit(cache=True)
def no_outputs(t, x, p, w, out):
    """The outputs kernel of a plant without outputs."""


@njit(cache=True)
def no_truth(x, p, w, pos, vel):
    """The truth kernel of a plant whose ground truth is its joint state alone."""


def work_array(nx: int) -> np.ndarray:
    """The scratch array ``advance`` needs for a state of nx entries."""
    return np.zeros((5, nx))


@template(nogil=True)
def advance(t, x, u, p, period, substeps, work, w, out):
    """x(t + period) into ``out`` from x(t) with u held: ``substeps`` RK4 steps of
    ``derivative``."""
    h = period / substeps
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    out[:] = x
    for i in range(substeps):
        ti = t + i * h
        derivative(ti, out, u, p, w, k1)
        axpy(out, 0.5 * h, k1, xs)
        derivative(ti + 0.5 * h, xs, u, p, w, k2)
        axpy(out, 0.5 * h, k2, xs)
        derivative(ti + 0.5 * h, xs, u, p, w, k3)
        axpy(out, h, k3, xs)
        derivative(ti + h, xs, u, p, w, k4)
        rk4_combine(out, k1, k2, k3, k4, h, out)
