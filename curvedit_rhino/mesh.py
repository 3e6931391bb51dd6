"""The network as panels: triangles, fold angles per edge, quality figures, FOLD.

Each grid cell is two triangles split along its kept diagonal (a-d), the
one Newton holds; ``faces_vertices`` are counter-clockwise seen from the
drawing's normal, the side a positive fold lifts towards.
"""
from __future__ import annotations

import numpy as np

from . import __version__, geometry
from .network import ANTIDIAGONAL, COLUMN, DIAGONAL, ROW

#: FOLD's frame_unit for Rhino's unit systems; others are "unit".
FOLD_UNITS = {"Millimeters": "mm", "Centimeters": "cm", "Meters": "m", "Inches": "in", "Microns": "um",
              "Nanometers": "nm", "PrinterPoints": "pt"}


def triangles(network):
    """(2c, 3) int: the triangles of every cell, counter-clockwise in the flat sheet."""
    cells = network.cells_vertices
    a, b, c, d = cells.T
    faces = np.concatenate([np.column_stack([a, b, d]), np.column_stack([a, d, c])])
    flat = network.vertices_xyz
    normal = np.cross(flat[faces[:, 1]] - flat[faces[:, 0]], flat[faces[:, 2]] - flat[faces[:, 0]]) @ network.normal
    faces[normal < 0] = faces[normal < 0][:, ::-1]
    return faces


def edge_fold_angles(network, positions, faces):
    """Signed fold angle of every mesh edge, degrees, in FOLD's sense.

    Positive for a valley (the faces fold towards the drawing's normal, the
    side of a positive fold angle), negative for a mountain, 0 on the border.

    Returns
    -------
    edges : (e, 2) int
    angles : (e,) float
    border : (e,) bool
    """
    half = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    owner = np.tile(np.arange(len(faces)), 3)
    key = np.sort(half, axis=1)
    edges, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    normals = np.cross(positions[faces[:, 1]] - positions[faces[:, 0]], positions[faces[:, 2]] - positions[faces[:, 0]])
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    angles = np.zeros(len(edges))
    # The face whose counter-clockwise boundary runs along the edge as sorted (u -> v), and the other one.
    forward = half[:, 0] == key[:, 0]
    left = np.full(len(edges), -1)
    right = np.full(len(edges), -1)
    left[inverse[forward]] = owner[forward]
    right[inverse[~forward]] = owner[~forward]
    inner = (left >= 0) & (right >= 0)
    u, v = edges[inner, 0], edges[inner, 1]
    axis = positions[v] - positions[u]
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    n1, n2 = normals[left[inner]], normals[right[inner]]
    # Turning from the left face's normal to the right one's about u -> v:
    # positive when the right face rises to the left face's front (a valley).
    angles[inner] = -np.degrees(np.arctan2(np.einsum("ij,ij->i", np.cross(n1, n2), axis),
                                           np.einsum("ij,ij->i", n1, n2)))
    return edges, angles, counts == 1


def angle_defects(positions, faces, interior):
    """2 pi minus the sum of the face angles at each interior vertex, radians."""
    sums = np.zeros(len(positions))
    for k in range(3):
        p, q, r = faces[:, k], faces[:, (k + 1) % 3], faces[:, (k + 2) % 3]
        e1, e2 = positions[q] - positions[p], positions[r] - positions[p]
        cos = np.einsum("ij,ij->i", e1, e2) / (np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1))
        np.add.at(sums, p, np.arccos(np.clip(cos, -1.0, 1.0)))
    return 2.0 * np.pi - sums[interior]


def interior_vertices(network):
    rows, columns = network.grid_shape
    index = np.arange(rows * columns).reshape(rows, columns)
    return index[1:-1, 1:-1].ravel()


def quality(result):
    """Quality figures of a FoldResult: strain, developability, crease lengths, crease angles."""
    network, positions = result.network, result.positions
    faces = triangles(network)
    interior = interior_vertices(network)
    defects = angle_defects(positions, faces, interior) if len(interior) else np.zeros(0)
    grid, flat = network.rows(positions), network.rows()
    creases = []
    for f, (low, mean, high) in zip(network.fold_rows, result.crease_summary):
        folded = float(np.linalg.norm(np.diff(grid[f], axis=0), axis=1).sum())
        drawn = float(np.linalg.norm(np.diff(flat[f], axis=0), axis=1).sum())
        creases.append({"row": int(f), "length_flat": drawn, "length_folded": folded,
                        "length_ratio": folded / drawn, "angle": {"min": low, "mean": mean, "max": high}})
    return {
        "max_strain": result.max_strain,
        "rms_strain": result.rms_strain,
        "developability": {
            "interior_vertices": int(len(interior)),
            "max_angle_defect_deg": float(np.degrees(np.abs(defects).max())) if len(defects) else 0.0,
            "rms_angle_defect_deg": float(np.degrees(np.sqrt(np.mean(defects**2)))) if len(defects) else 0.0,
        },
        "creases": creases,
    }


def fold_document(result, *, unit_system="None", title="CURVED.IT fold"):
    """A FOLD 1.2 document: the crease pattern (flat) and the folded form as a second frame.

    ``edges_assignment``: B on the border, M or V where the folded form bends
    (the fold rows, and the columns where the sheet bends), F where it stays
    flat, J for the triangulating diagonals (the panels stay flat across
    them); ``edges_foldAngle`` in degrees, positive for valleys.
    """
    network = result.network
    faces = triangles(network)
    edges, angles, border = edge_fold_angles(network, result.positions, faces)
    kind = _edge_kinds(network, edges)
    assignment = np.where(angles > 1e-6, "V", np.where(angles < -1e-6, "M", "F")).astype(object)
    # A diagonal across a flat panel only triangulates it (J); across a panel
    # that bends (between two folds) it is a fold like any other.
    flat_diagonal = (kind == DIAGONAL) & (np.abs(angles) <= 1e-6)
    assignment[flat_diagonal] = "J"
    assignment[border] = "B"
    fold_angle = np.where((assignment == "F") | (assignment == "B") | (assignment == "J"), 0.0, angles)
    origin = network.vertices_xyz.mean(axis=0)
    u, v = geometry.plane_axes(network.normal)
    flat2d = np.column_stack([(network.vertices_xyz - origin) @ u, (network.vertices_xyz - origin) @ v])
    unit = FOLD_UNITS.get(unit_system, "unit")
    return {
        "file_spec": 1.2,
        "file_creator": f"curvedit-rhino {__version__}",
        "file_classes": ["singleModel"],
        "frame_title": title,
        "frame_classes": ["creasePattern"],
        "frame_attributes": ["2D"],
        "frame_unit": unit,
        "vertices_coords": flat2d.tolist(),
        "edges_vertices": edges.tolist(),
        "edges_assignment": assignment.tolist(),
        "edges_foldAngle": [float(a) for a in fold_angle],
        "faces_vertices": faces.tolist(),
        "file_frames": [{
            "frame_title": f"{title}: folded form",
            "frame_classes": ["foldedForm"],
            "frame_attributes": ["3D"],
            "frame_parent": 0,
            "frame_inherit": True,
            "frame_unit": unit,
            "vertices_coords": result.positions.tolist(),
        }],
    }


def _edge_kinds(network, edges):
    """ROW, COLUMN or DIAGONAL of each mesh edge (by the network's spring of the same two particles)."""
    springs = np.sort(network.edges_vertices, axis=1)
    lookup = {(int(a), int(b)): int(k) for (a, b), k in zip(springs, network.edges_kind) if k != ANTIDIAGONAL}
    return np.array([lookup.get((int(a), int(b)), ROW) for a, b in edges])


__all__ = ["triangles", "edge_fold_angles", "quality", "fold_document", "COLUMN"]
