"""The points of a parameter sweep: ranges of parameters and how to sample them.

A :class:`ParameterRange` is one parameter from ``lo`` to ``hi`` (``NAME=LO:HI:N`` on the
command line); :func:`sample_points` turns the ranges into the sweep's points, as a full
grid, a Latin hypercube (:class:`scipy.stats.qmc.LatinHypercube`: every parameter's range
cut into K strata, each hit once) or uniform random points.

Examples
--------
>>> ranges = [ParameterRange.parse("m5=10:30:3"), ParameterRange.parse("a4=0.2:0.4:2")]
>>> sample_points(ranges, "grid").tolist()
[[10.0, 0.2], [10.0, 0.4], [20.0, 0.2], [20.0, 0.4], [30.0, 0.2], [30.0, 0.4]]
>>> sample_points(ranges, "lhs", points=4, seed=1).shape
(4, 2)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robomodel.core.errors import Error

__all__ = ["MAX_POINTS", "METHODS", "ParameterRange", "SweepError", "sample_points"]

METHODS = ("grid", "lhs", "random")

MAX_POINTS = 10**7
"""The most points a sweep may have (a grid multiplies up quickly; the results of ten million
points, some 30 numbers each, take 2.4 GB of memory when they are merged)."""


class SweepError(Error, ValueError):
    """A sweep that cannot be run as asked: the message names the option and the reason."""


@dataclass(frozen=True)
class ParameterRange:
    """One swept parameter: ``count`` values from ``lo`` to ``hi`` on a grid (the ends
    included), or the interval ``[lo, hi]`` for Latin-hypercube and random samples.

    Attributes
    ----------
    name : str
        A parameter of the robot file (or ``payload``, kg, see
        :func:`robomodel.description.variants.with_payload`).
    lo, hi : float
        In the robot file's units.
    count : int
        Grid values; 1 holds the parameter at ``lo``.
    """

    name: str
    lo: float
    hi: float
    count: int = 1

    @classmethod
    def parse(cls, text: str) -> ParameterRange:
        """``NAME=LO:HI:N``, ``NAME=LO:HI`` (N = 5) or ``NAME=VALUE`` (held there).

        Raises
        ------
        SweepError
            Anything else, naming what is wrong.
        """
        name, sep, spec = text.partition("=")
        name = name.strip()
        if not sep or not name or not spec.strip():
            raise SweepError(
                "expected NAME=LO:HI:N (e.g. m5=10:30:5)", argument="ranges", item=f"'{text}'"
            )
        parts = [p.strip() for p in spec.split(":")]
        if len(parts) > 3:
            raise SweepError(f"expected LO:HI:N, got '{spec}'", argument="ranges", item=name)
        try:
            values = [float(p) for p in parts[:2]]
        except ValueError:
            raise SweepError(
                f"'{spec}' has a bound that is not a number", argument="ranges", item=name
            ) from None
        if not all(math.isfinite(v) for v in values):
            raise SweepError(
                f"the bounds must be finite, got '{spec}'", argument="ranges", item=name
            )
        lo, hi = (values[0], values[0]) if len(values) == 1 else values
        count = 1 if len(parts) == 1 else 5
        if len(parts) == 3:
            try:
                count = int(parts[2])
            except ValueError:
                raise SweepError(
                    f"N must be a whole number, got '{parts[2]}'", argument="ranges", item=name
                ) from None
        if count < 1:
            raise SweepError(f"N must be at least 1, got {count}", argument="ranges", item=name)
        if hi < lo:
            raise SweepError(
                f"the upper bound {hi:g} is below the lower {lo:g}", argument="ranges", item=name
            )
        if count > 1 and hi == lo:
            raise SweepError(
                f"{count} values between equal bounds {lo:g}", argument="ranges", item=name
            )
        return cls(name, lo, hi, count)

    def grid(self) -> np.ndarray:
        """The grid values, (count,)."""
        return np.linspace(self.lo, self.hi, self.count) if self.count > 1 else np.array([self.lo])


def sample_points(
    ranges: Sequence[ParameterRange],
    method: str = "grid",
    *,
    points: int | None = None,
    seed: int = 0,
) -> np.ndarray:
    """The sweep's parameter values, one row per point.

    Parameters
    ----------
    ranges
        The swept parameters (their order is the columns').
    method : {"grid", "lhs", "random"}
        Every combination of the grid values (the last parameter varies fastest); a Latin
        hypercube of ``points``; or ``points`` uniform random points.
    points
        The number of points of ``lhs`` and ``random`` (required there; not for a grid).
    seed
        For ``lhs`` and ``random``: the same seed gives the same points.

    Returns
    -------
    numpy.ndarray, shape (K, len(ranges))

    Raises
    ------
    SweepError
        An unknown method, a missing or bad ``points``, a repeated parameter, too many
        points.
    """
    if method not in METHODS:
        raise SweepError(f"must be one of {', '.join(METHODS)}, not '{method}'", argument="sample")
    names = [r.name for r in ranges]
    repeated = sorted({k for k in names if names.count(k) > 1})
    if repeated:
        raise SweepError("given twice", argument="ranges", item=repeated[0])
    if method == "grid":
        if points is not None:
            raise SweepError(
                "a grid has the points of its ranges (NAME=LO:HI:N)", argument="points"
            )
        total = math.prod(r.count for r in ranges)
        if total > MAX_POINTS:
            raise SweepError(
                f"the grid has {total:,} points, more than {MAX_POINTS:,}", argument="ranges"
            )
        if not ranges:
            return np.zeros((1, 0))
        mesh = np.meshgrid(*(r.grid() for r in ranges), indexing="ij")
        return np.column_stack([m.reshape(-1) for m in mesh])
    if points is None or points < 1:
        raise SweepError(
            f"sampling by {method} needs the number of points (1 or more)", argument="points"
        )
    if points > MAX_POINTS:
        raise SweepError(f"{points:,} points, more than {MAX_POINTS:,}", argument="points")
    lo = np.array([r.lo for r in ranges])
    hi = np.array([r.hi for r in ranges])
    if not ranges:
        return np.zeros((points, 0))
    if method == "lhs":
        from scipy.stats import qmc

        unit = qmc.LatinHypercube(d=len(ranges), seed=seed).random(points)
    else:
        unit = np.random.default_rng(seed).random((points, len(ranges)))
    return lo + unit * (hi - lo)
