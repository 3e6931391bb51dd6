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
    return _rotate_beyond(network, network.vertices_xyz, angles_deg, lambda fold_row: network.fold_curves[fold_row - 1])


def refold(network, positions, angles_deg):
    """Fold a folded form further: rotate about the current fold rows.

    The continuation step of the Newton solver: the same rotation as
    :func:`fold_start`, with the axis taken from the fold row's current
    polyline instead of the flat fold curve.
    """
    grid = network.rows(positions)
    return _rotate_beyond(network, positions, angles_deg, lambda fold_row: grid[fold_row])


def _rotate_beyond(network, positions, angles_deg, axis_polyline):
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
        polyline = axis_polyline(fold_row)
        if polyline is network.fold_curves[fold_row - 1]:
            foot, tangent = flat_foot, flat_tangent
        else:
            foot, tangent, _ = geometry.closest_points_on_polyline(polyline, moving)
        rotated = geometry.rotate_about_axes(moving, foot, tangent, sign * np.radians(angle))
        out[beyond] = rotated.reshape(rows - fold_row - 1, columns, 3)
    return out.reshape(-1, 3)


def cell_normals(network, positions):
    """Unit normal of each grid cell (row direction x column direction), (c, 3) float."""
    a, b, c, d = (positions[network.cells_vertices[:, k]] for k in range(4))
    normals = geometry.cross((b - a) + (d - c), (c - a) + (d - b))
    return normals / np.linalg.norm(normals, axis=1)[:, None]


def crease_angles(network, positions, reference=None):
    """Signed fold angle along each crease segment, degrees.

    The dihedral angle between the two cells that share a segment of a fold row,
    0 for a flat sheet, positive where the far side is lifted towards the
    drawing's normal (the sign convention of the fold angle).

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
    divisions = network.divisions
    flat_normals = cell_normals(network, network.vertices_xyz)
    normals = cell_normals(network, positions)
    grid = network.rows(positions)
    result = []
    for k, fold_row in enumerate(network.fold_rows):
        below = slice((fold_row - 1) * divisions, fold_row * divisions)
        above = slice(fold_row * divisions, (fold_row + 1) * divisions)
        axis = grid[fold_row, 1:] - grid[fold_row, :-1]
        axis /= np.linalg.norm(axis, axis=1)[:, None]
        n1, n2 = normals[below], normals[above]
        angle = np.arctan2(np.einsum("ij,ij->i", geometry.cross(n1, n2), axis), np.einsum("ij,ij->i", n1, n2))
        orientation = np.sign(flat_normals[below] @ network.normal)
        degrees = np.degrees(angle * orientation)
        if reference is not None:
            centre = float(reference[k])
            degrees = centre + (degrees - centre + 180.0) % 360.0 - 180.0
        result.append(degrees)
    return result


def crease_summary(network, positions, reference=None):
    """(min, mean, max) of the crease angle, degrees, per fold row."""
    return [(float(a.min()), float(a.mean()), float(a.max()))
            for a in crease_angles(network, positions, reference)]
