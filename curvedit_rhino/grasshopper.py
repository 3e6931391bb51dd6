"""The core for a Grasshopper script component (``toolbar/curvedit_grasshopper.py``).

Takes curves with ``PointAt`` and ``Domain`` (RhinoCommon in Grasshopper,
rhino3dm in the tests) and returns plain data, which the component turns
into Rhino polylines.
"""
from __future__ import annotations

from . import sampling
from .api import fold_polylines


def solve_component(curves, divisions=20, angle=60.0, solver="newton", tolerance=None, hold_angle=False):
    """Fold curves given in order (edge1, fold(s), edge2).

    Returns
    -------
    dict
        ``rows`` and ``columns``: lists of point lists ``[(x, y, z), ...]``;
        ``max_strain``, ``converged``, ``crease_angle`` (min, mean, max of the
        first fold), ``crease_angles`` (one per fold), ``message``.
    """
    points = [sampling.sample_curve(c, tolerance, f"curve {k + 1}") for k, c in enumerate(curves)]
    angles = angle if isinstance(angle, (list, tuple)) and len(angle) > 1 else (
        angle[0] if isinstance(angle, (list, tuple)) else angle)
    result = fold_polylines(points, divisions=int(divisions), angle=angles, solver=solver,
                            absolute_tolerance=tolerance, hold_angle=hold_angle)
    rows, columns = result.polylines()
    return {
        "rows": [[tuple(map(float, p)) for p in row] for row in rows],
        "columns": [[tuple(map(float, p)) for p in col] for col in columns],
        "max_strain": result.max_strain,
        "converged": result.converged,
        "crease_angle": result.crease_angle,
        "crease_angles": result.crease_summary,
        "message": result.solve.message if result.solve is not None else "flat: nothing to relax",
    }
