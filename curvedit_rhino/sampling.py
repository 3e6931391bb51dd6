"""Dense samples of a curve from its evaluator alone.

rhino3dm (headless) and RhinoCommon (the Rhino button) both give a curve's
``PointAt`` and ``Domain``; sampling through those two alone makes both
paths see exactly the same points for the same curve.
"""
from __future__ import annotations

import numpy as np

from .errors import InputError

#: Most samples taken of one curve.
MAX_SAMPLES = 2_000_000


def xyz(point):
    """(x, y, z) of a rhino3dm or RhinoCommon point."""
    return (point.X, point.Y, point.Z)


def sample_by_evaluation(point_at, t0, t1, tolerance, *, initial=256, label="curve"):
    """Sample a parametric curve until every chord is within ``tolerance`` of it.

    Starts from ``initial`` equal parameter steps and halves, level by level,
    each interval whose chord midpoint lies further than ``tolerance`` from the
    curve's point at the middle parameter; kinks (a polyline's corners, a
    PolyCurve's joints) get refined to the tolerance, straight or gently
    curved stretches stay coarse.

    Parameters
    ----------
    point_at : callable(float) -> point with X, Y, Z
    t0, t1 : float
        The parameter domain.
    tolerance : float

    Returns
    -------
    (k, 3) float
    """
    if not (np.isfinite(t0) and np.isfinite(t1)) or t1 <= t0:
        raise InputError(f"{label}: has an empty parameter domain")
    params = np.linspace(t0, t1, initial + 1)
    points = np.array([xyz(point_at(float(t))) for t in params])
    active = np.arange(initial)  # intervals [params[i], params[i + 1]] still to check
    while len(active):
        if not np.all(np.isfinite(points)):
            raise InputError(f"{label}: evaluates to points that are not finite")
        middle_t = 0.5 * (params[active] + params[active + 1])
        middle = np.array([xyz(point_at(float(t))) for t in middle_t])
        deviation = np.linalg.norm(middle - 0.5 * (points[active] + points[active + 1]), axis=1)
        # Keep every midpoint (they are exact points of the curve); check again
        # the halves of the intervals that were too far.
        params = np.insert(params, active + 1, middle_t)
        points = np.insert(points, active + 1, middle, axis=0)
        split = active[deviation > tolerance]
        if len(points) + 2 * len(split) > MAX_SAMPLES:
            break
        shifted = split + np.searchsorted(active, split)  # positions after the insertions
        active = np.sort(np.concatenate([shifted, shifted + 1]))
    if not np.all(np.isfinite(points)):
        raise InputError(f"{label}: evaluates to points that are not finite")
    return points


def sample_curve(curve, absolute_tolerance=None, label="curve"):
    """Dense samples of a rhino3dm or RhinoCommon curve, through PointAt and Domain.

    The curve's size, for the sampling tolerance, comes from a first coarse
    set of its points (neither library's bounding box is needed).

    Returns
    -------
    (k, 3) float
    """
    from .tolerance import Tolerance

    domain = curve.Domain
    t0, t1 = float(domain.T0), float(domain.T1)
    if not (np.isfinite(t0) and np.isfinite(t1)) or t1 <= t0:
        raise InputError(f"{label}: has an empty parameter domain")
    coarse = np.array([xyz(curve.PointAt(float(t))) for t in np.linspace(t0, t1, 65)])
    if not np.all(np.isfinite(coarse)):
        raise InputError(f"{label}: evaluates to points that are not finite")
    tolerance = Tolerance.of_points(coarse, absolute=absolute_tolerance)
    return sample_by_evaluation(curve.PointAt, t0, t1, tolerance.sampling, label=label)
