"""The fold (paper, 3.3.4) and the crease angle it reaches.

Each particle beyond a fold curve rotates about its closest point on that curve,
with the curve's tangent there as the axis, by the fold angle. This is only the
starting form: the relaxation that follows changes the angle, so the angle
reached is measured on the result by :func:`crease_angles`.
"""
from __future__ import annotations

import numpy as np

from . import geometry


def fold_start(network, angles_deg):
    """Rotate the particles beyond each fold curve by its angle.

    Parameters
    ----------
    network : Network
    angles_deg : sequence of float
        One angle per fold row, degrees. A positive angle lifts the far side
        (rows after the fold) towards ``network.normal``.

    Returns
    -------
    (n, 3) float
        Start positions for the relaxation.
    """
    return _rotate_beyond(network, network.vertices_xyz, angles_deg, None)


def refold(network, positions, angles_deg):
    """Fold a folded form further: rotate about the current fold rows.

    The continuation step of the Newton solver: the same rotation as
    :func:`fold_start`, with the axis taken from the fold row's current
    polyline instead of the flat fold curve.
    """
    grid = network.rows(positions)
    return _rotate_beyond(network, positions, angles_deg, lambda fold_row: grid[fold_row])


def _rotate_beyond(network, positions, angles_deg, axis_polyline):
    """Rotate the rows beyond each fold; axes on ``axis_polyline(fold_row)``, or on the flat fold curve if None."""
    flat = network.rows()
    rows, columns = network.grid_shape
    out = network.rows(positions).copy()
    # Last fold first: every axis is still where it was when it is used, and the
    # rows beyond an earlier fold carry the later folds with them (a kinematic chain).
    for fold_row, angle in reversed(list(zip(network.fold_rows, angles_deg))):
        if angle == 0:
            continue
        beyond = slice(fold_row + 1, rows)
        flat_beyond = flat[beyond].reshape(-1, 3)
        # Which way lifts towards the normal is decided on the flat sheet.
        flat_foot, flat_tangent, _ = geometry.closest_points_on_polyline(network.fold_curves[fold_row - 1], flat_beyond)
        lift = np.einsum("ij,j->i", geometry.cross(flat_tangent, flat_beyond - flat_foot), network.normal)
        sign = np.where(lift >= 0, 1.0, -1.0)
        moving = out[beyond].reshape(-1, 3)
        if axis_polyline is None:
            foot, tangent = flat_foot, flat_tangent
        else:
            foot, tangent, _ = geometry.closest_points_on_polyline(axis_polyline(fold_row), moving)
        rotated = geometry.rotate_about_axes(moving, foot, tangent, sign * np.radians(angle))
        out[beyond] = rotated.reshape(rows - fold_row - 1, columns, 3)
    return out.reshape(-1, 3)


def crease_hinges(network):
    """Per fold row: the hinge (a, d) and wings (b, c) of each crease segment, and a sign.

    Segment j of fold row f is the edge (f, j)-(f, j + 1); its wings are the
    particle before it on the row below, (f - 1, j), and the one after it on
    the row above, (f + 1, j + 1): the corners of the triangles of the two
    cells that contain the segment. The sign makes a positive reading mean
    the far side lifted towards the drawing's normal; it is found once, by
    a small test fold, and kept on the network.
    """
    cached = getattr(network, "_crease_hinges", None)
    if cached is not None:
        return cached
    grid = np.arange(network.grid_shape[0] * network.grid_shape[1]).reshape(network.grid_shape)
    rows = [(grid[f, :-1], grid[f, 1:], grid[f - 1, :-1], grid[f + 1, 1:]) for f in network.fold_rows]
    base, probe = network.vertices_xyz, fold_start(network, np.full(len(rows), 5.0))
    signs = []
    for a, d, b, c in rows:
        change = (geometry.dihedral(probe[a], probe[d], probe[b], probe[c], False)[0]
                  - geometry.dihedral(base[a], base[d], base[b], base[c], False)[0])
        signs.append(1.0 if np.mean(change) >= 0 else -1.0)
    network._crease_hinges = (rows, np.array(signs))
    return network._crease_hinges


def crease_angles(network, positions, reference=None):
    """Signed fold angle along each crease segment, degrees.

    The dihedral angle, about the segment, of the triangles of the two cells
    that contain it (:func:`crease_hinges`): on planar cells, the cells'
    dihedral angle. 0 for a flat sheet, positive where the far side is lifted
    towards the drawing's normal (the sign convention of the fold angle).

    Parameters
    ----------
    reference : sequence of float, optional
        The requested angle per fold: readings are unwrapped to within 180
        degrees of it, so a crease folded past 180 (the sheets through each
        other) reads as more than 180 instead of jumping to the other sign.

    Returns
    -------
    list of (divisions,) float
        One array per fold row.
    """
    rows, signs = crease_hinges(network)
    result = []
    for k, ((a, d, b, c), sign) in enumerate(zip(rows, signs)):
        angle = geometry.dihedral(positions[a], positions[d], positions[b], positions[c], False)[0]
        degrees = np.degrees(sign * angle)
        if reference is not None:
            centre = float(reference[k])
            degrees = centre + (degrees - centre + 180.0) % 360.0 - 180.0
        result.append(degrees)
    return result


def crease_summary(network, positions, reference=None):
    """(min, mean, max) of the crease angle, degrees, per fold row."""
    return [(float(a.min()), float(a.mean()), float(a.max()))
            for a in crease_angles(network, positions, reference)]
