"""Designs over ``component.variable`` ranges: a full grid, a Latin hypercube (scipy's
``qmc``) or plain Monte Carlo, seeded, so that the same command gives the same design.

A design is first drawn on the unit cube and then scaled to the ranges: linearly, or in
the logarithm for a range marked ``log``. Integer variables (a noise seed, an
enumeration) are rounded to the nearest integer after scaling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .evaluator import SweepError

#: The design kinds, by their command-line names.
KINDS = ("grid", "lhs", "mc")


@dataclass(frozen=True)
class Range:
    """One varied parameter: ``component.variable`` over [lo, hi]."""

    path: str
    lo: float
    hi: float
    log: bool = False


def parse_vary(text: str) -> Range:
    """``component.variable=lo:hi`` or ``component.variable=lo:hi:log``."""
    path, eq, spec = text.partition("=")
    path = path.strip()
    if not eq or "." not in path:
        raise SweepError(f"--vary {text!r}: expected component.variable=lo:hi (for instance plant.bulk_modulus=5.6e8:1.12e9)")
    parts = spec.split(":")
    log = len(parts) == 3 and parts[2].strip() == "log"
    if len(parts) != 2 and not log:
        raise SweepError(f"--vary {text!r}: the range must be lo:hi or lo:hi:log")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise SweepError(f"--vary {text!r}: {parts[0]!r} and {parts[1]!r} must both be numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise SweepError(f"--vary {text!r}: the bounds must be finite")
    if lo > hi:
        raise SweepError(f"--vary {text!r}: lo = {lo:g} is greater than hi = {hi:g}")
    if log and lo <= 0:
        raise SweepError(f"--vary {text!r}: a log range needs lo > 0, got {lo:g}")
    return Range(path, lo, hi, log)


def parse_value(text: str) -> int | float | bool | str:
    """A ``--set`` value: an integer, a float, true/false, or else the text itself."""
    t = text.strip()
    for convert in (int, float):
        try:
            return convert(t)
        except ValueError:
            pass
    if t.lower() in ("true", "false"):
        return t.lower() == "true"
    return t


def parse_set(text: str) -> tuple[str, int | float | bool | str]:
    """``component.variable=value``."""
    path, eq, value = text.partition("=")
    if not eq or "." not in path.strip() or not value.strip():
        raise SweepError(f"--set {text!r}: expected component.variable=value")
    return path.strip(), parse_value(value)


def unit_design(kind: str, dims: int, points: int | None, levels: int, seed: int) -> np.ndarray:
    """Points in [0, 1]^dims, one row each: the grid's levels^dims corners and inner
    points (the first variable slowest), or ``points`` draws seeded with ``seed``."""
    if kind not in KINDS:
        raise SweepError(f"--design {kind!r}: known designs are {', '.join(KINDS)}")
    if dims == 0:
        return np.zeros((1, 0))
    if kind == "grid":
        if levels < 2:
            raise SweepError(f"--levels {levels}: a grid needs at least 2 levels per parameter")
        axes = np.meshgrid(*[np.linspace(0.0, 1.0, levels)] * dims, indexing="ij")
        return np.stack([a.ravel() for a in axes], axis=1)
    if points is None or points < 1:
        raise SweepError(f"--points: a {kind} design needs a number of points of at least 1")
    rng = np.random.default_rng(seed)
    if kind == "lhs":
        from scipy.stats import qmc

        return qmc.LatinHypercube(d=dims, rng=rng).random(points)
    return rng.random((points, dims))


def scale(unit: np.ndarray, ranges: list[Range], integer: list[bool]) -> list[dict[str, int | float]]:
    """The design's parameter values, one dict per point, in the ranges' order."""
    out = []
    for row in unit:
        point: dict[str, int | float] = {}
        for u, r, is_int in zip(row, ranges, integer):
            if r.log:
                x = math.exp(math.log(r.lo) + float(u) * (math.log(r.hi) - math.log(r.lo)))
            else:
                x = r.lo + float(u) * (r.hi - r.lo)
            # Rounding can step past a bound by an ulp; the range was checked, so clamp.
            x = min(max(x, r.lo), r.hi)
            point[r.path] = int(round(x)) if is_int else x
        out.append(point)
    return out
