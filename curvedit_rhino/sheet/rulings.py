"""Rulings of a folded sheet: the straight lines found from the form.

A developable surface is ruled: through each point of a curved patch runs
one straight line, along the direction of zero normal curvature, and that
line is straight on the flat sheet as well. Per triangle the shape operator
is estimated from its edges' dihedral angles (in the flat sheet's
coordinates, which the isometry keeps),

    S_T = sum_i theta_i |e_i| / (2 A_T) n_i n_i^T,

``n_i`` the in-plane unit normal of edge i and ``theta_i`` its dihedral
angle (crease and border edges left out: a crease is not the sheet's
bending). The per-vertex operator is the area-weighted mean over its
triangles; the ruling direction is the eigenvector of the smaller
eigenvalue (in magnitude). From seeds beside every crease (and along the
border) a straight line is traced both ways on the flat sheet until it
leaves the sheet, meets a crease, enters a flat region or the local ruling
direction turns away from it; the line's ends are mapped onto the folded
form by barycentric interpolation.
"""
from __future__ import annotations

import numpy as np

#: A traced line stops where the local ruling direction differs from it by more than this (radians).
TURN_LIMIT = np.radians(20.0)


def shape_operators(sheet, x):
    """Per-vertex 2x2 shape operator on the flat sheet, (n, 2, 2) float, and per-triangle ones (f, 2, 2)."""
    flat = sheet.vertices_xyz[:, :2]
    faces = sheet.faces_vertices
    area = sheet.faces_area
    theta = sheet.fold_angles(x)
    theta = np.where(sheet.hinge_bends, theta, 0.0)
    edges = sheet.edges_vertices[sheet.hinge_edge]
    vec = flat[edges[:, 1]] - flat[edges[:, 0]]
    length = np.linalg.norm(vec, axis=1)
    normal = np.column_stack([-vec[:, 1], vec[:, 0]]) / length[:, None]
    outer = normal[:, :, None] * normal[:, None, :] * (theta * length)[:, None, None]
    S_face = np.zeros((len(faces), 2, 2))
    for side in range(2):
        face = sheet.edges_faces[sheet.hinge_edge, side]
        np.add.at(S_face, face, outer / (2.0 * area[face])[:, None, None])
    S_vertex = np.zeros((len(flat), 2, 2))
    weight = np.zeros(len(flat))
    for k in range(3):
        np.add.at(S_vertex, faces[:, k], S_face * area[:, None, None])
        np.add.at(weight, faces[:, k], area)
    return S_vertex / np.maximum(weight, 1e-300)[:, None, None], S_face


def _ruling_of(S):
    """Unit ruling direction(s) and largest |curvature| of (k, 2, 2) shape operators."""
    values, vectors = np.linalg.eigh(S)
    small = np.argmin(np.abs(values), axis=1)
    rows = np.arange(len(S))
    return vectors[rows, :, small], np.abs(values).max(axis=1)


class _Locator:
    """Which flat triangle holds a point, and its barycentric coordinates."""

    def __init__(self, flat, faces):
        from scipy.spatial import cKDTree

        self.flat, self.faces = flat, faces
        self.tree = cKDTree(flat[faces].mean(axis=1))
        self.k = min(12, len(faces))

    def locate(self, p):
        _, candidates = self.tree.query(p, k=self.k)
        for f in np.atleast_1d(candidates):
            a, b, c = self.flat[self.faces[f]]
            m = np.column_stack([b - a, c - a])
            try:
                u, v = np.linalg.solve(m, p - a)
            except np.linalg.LinAlgError:
                continue
            if u >= -1e-9 and v >= -1e-9 and u + v <= 1 + 1e-9:
                return int(f), np.array([1 - u - v, u, v])
        return None, None


def trace_rulings(sheet, x, *, seeds_per_crease=24, step=None, flat_curvature=None):  # noqa: C901
    """Straight lines of the folded sheet.

    Parameters
    ----------
    sheet : Sheet
    x : (n, 3) float
        The folded form, in the sheet's local frame.
    seeds_per_crease : int
        Seeds on each side of each crease (and as many along the border).
    step : float, optional
        Marching step on the flat sheet; default half the mean edge length.
    flat_curvature : float, optional
        Below this largest |curvature| the sheet counts as flat (no ruling
        there); default 1e-2 / the sheet's size.

    Returns
    -------
    flat_lines, folded_lines : (k, 2, 3) float
        Each ruling's ends on the flat sheet (z = 0) and on the folded form.
    """
    # One tracing loop: seeds, steps, stops at creases, borders and turns share its state; kept whole.
    flat = sheet.vertices_xyz[:, :2]
    faces = sheet.faces_vertices
    size = sheet.size
    step = 0.5 * float(sheet.edges_restlength.mean()) if step is None else float(step)
    flat_curvature = 1e-2 / size if flat_curvature is None else float(flat_curvature)
    S_vertex, _ = shape_operators(sheet, x)
    locator = _Locator(flat, faces)
    crease_vertex = np.zeros(len(flat), dtype=bool)
    for edges in sheet.crease_edges:
        crease_vertex[sheet.edges_vertices[edges].ravel()] = True

    def field_at(face, bary):
        S = np.einsum("k,kij->ij", bary, S_vertex[faces[face]])
        d, kappa = _ruling_of(S[None])
        return d[0], kappa[0]

    def march(p, d):
        """Walk from p along d while the line stays a ruling; the last point inside."""
        last = p
        for _ in range(int(4 * size / step) + 1):
            q = last + step * d
            face, bary = locator.locate(q)
            if face is None:
                return _to_border(last, q, locator)
            if np.any(crease_vertex[faces[face]]) and np.linalg.norm(q - p) > 2 * step:
                return q
            local, kappa = field_at(face, bary)
            if kappa < flat_curvature or abs(float(local @ d)) < np.cos(TURN_LIMIT):
                return q
            last = q
        return last

    seeds = []
    adjacency = np.zeros(len(faces), dtype=bool)
    for edges in sheet.crease_edges:
        for side in range(2):
            fs = sheet.edges_faces[edges, side]
            pick = fs[np.linspace(0, len(fs) - 1, min(len(fs), seeds_per_crease)).astype(int)]
            adjacency[pick] = True
    border = sheet.edges_faces[sheet.edges_assignment == "B"].max(axis=1)
    if len(border):
        adjacency[border[np.linspace(0, len(border) - 1, min(len(border), seeds_per_crease)).astype(int)]] = True
    seeds = np.nonzero(adjacency)[0]
    flat_lines, folded_lines = [], []
    for f in seeds:
        p = flat[faces[f]].mean(axis=0)
        d, kappa = field_at(f, np.full(3, 1.0 / 3.0))
        if kappa < flat_curvature:
            continue
        ends = [march(p, d), march(p, -d)]
        if np.linalg.norm(ends[1] - ends[0]) < 2 * step:
            continue
        mapped = []
        for end in ends:
            face, bary = locator.locate(end)
            if face is None:
                face, bary = locator.locate(end + 1e-9 * (p - end))
            if face is None:
                break
            mapped.append(bary @ x[faces[face]])
        if len(mapped) == 2:
            flat_lines.append([[*ends[0], 0.0], [*ends[1], 0.0]])
            folded_lines.append(mapped)
    return np.array(flat_lines, dtype=float).reshape(-1, 2, 3), np.array(folded_lines, dtype=float).reshape(-1, 2, 3)


def _to_border(inside, outside, locator, iterations=30):
    """Bisect between a point inside the sheet and one outside: a point on its border."""
    for _ in range(iterations):
        mid = 0.5 * (inside + outside)
        if locator.locate(mid)[0] is None:
            outside = mid
        else:
            inside = mid
    return inside


def straightness(sheet, x, flat_lines, samples=9):
    """Largest distance of each folded ruling from its chord, relative to its length, (k,) float.

    Points along the flat line are mapped onto the folded form; a true
    ruling maps onto a straight line.
    """
    locator = _Locator(sheet.vertices_xyz[:, :2], sheet.faces_vertices)
    out = []
    for line in flat_lines:
        pts = []
        for t in np.linspace(0.02, 0.98, samples):
            p = (1 - t) * line[0, :2] + t * line[1, :2]
            face, bary = locator.locate(p)
            if face is not None:
                pts.append(bary @ x[sheet.faces_vertices[face]])
        pts = np.array(pts)
        if len(pts) < 3:
            out.append(np.nan)
            continue
        chord = pts[-1] - pts[0]
        length = np.linalg.norm(chord)
        rel = pts - pts[0]
        off = rel - np.outer(rel @ chord / length**2, chord)
        out.append(float(np.linalg.norm(off, axis=1).max() / length))
    return np.array(out)
