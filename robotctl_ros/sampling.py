"""Sample time as integers: the period in whole nanoseconds, t_k = k·period_ns, so the sample
time is bit-identical in the offline runner, in the plant node and in a controller that reads it
back from a message stamp."""
from __future__ import annotations

from robotctl_ros.params import ParameterError

NS_PER_S = 1_000_000_000


def seconds(t_ns: int) -> float:
    """Sample time in seconds from integer nanoseconds (the one conversion used everywhere)."""
    return t_ns * 1e-9


def period_ns(period_s: float, key: str = "period_s") -> int:
    """The period in whole nanoseconds; a period that is not a whole number of ns is an error."""
    ns = round(period_s * NS_PER_S)
    if ns <= 0 or abs(ns - period_s * NS_PER_S) > 1e-3:
        raise ParameterError(key, f"must be a positive whole number of nanoseconds, "
                             f"got {period_s}")
    return ns


def n_samples(duration_s: float, period_s: float, key: str = "duration_s") -> int:
    """Number of control samples in a run of ``duration_s``: a whole number of periods, at
    least one; anything else is a ParameterError naming ``key`` (a run shorter than one period,
    or one that would end between two samples, is not the run that was asked for)."""
    samples = duration_s / period_s
    n = round(samples)
    if n < 1:
        raise ParameterError(key, f"{duration_s} s is shorter than one period ({period_s} s): "
                             f"not one sample would run")
    if abs(samples - n) > 1e-6 * max(1.0, samples):
        raise ParameterError(key, f"{duration_s} s is not a whole number of periods of "
                             f"{period_s} s ({samples:.6g} samples): give a multiple of the "
                             f"period, e.g. {n * period_s:.9g} s")
    return n
