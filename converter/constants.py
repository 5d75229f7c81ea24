"""Numerical tolerances, in one place: what counts as nothing, parallel, or unchanged.

Tuning of the method itself (how far, how many, how deep) sits with its stage; these are only
the limits of floating-point geometry, shared by every stage.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    zero: float = 1e-12  # a length, norm or sine below this is nothing: no direction to go by
    parallel: float = 1e-9  # unit directions whose cross product is shorter than this are parallel
    direction: float = 1e-6  # an axis shorter than this (or a sine, near a half turn) gives no direction
    identity: float = 1e-7  # a rotation this close to the identity is no rotation
    rounding: float = 1e-9  # a length's share that rounding may add or take away
    weld: float = 1e-6  # vertices of two parts this fraction of r0 apart are one welded vertex


tol = Tolerances()
