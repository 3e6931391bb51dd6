"""Second derivatives of the sheet's bending and conditions: the Hessian of the sheet's Lagrangian.

The sheet solver's optimising steps (:func:`curvedit_rhino.sheet.solve.solve_sheet_once`) are
Newton steps on the manifold of the conditions: their matrix is the Hessian of the Lagrangian

    L(x, y) = E(x) / 2 + y . c(x),

``E`` the hinge bending (:class:`curvedit_rhino.terms.HingeBending`), ``c`` the conditions of
:class:`curvedit_rhino.sheet.solve.SheetConditions` and ``y`` their multipliers, the edges' tensions
and the creases' moments. Without the conditions' curvature (Gauss-Newton) the step leaves out what
a tension or a compression does to the sheet out of its plane, and the descent is linear at best.

- A length condition ``(|e|^2 - d^2) / (2 d)`` has the constant Hessian ``[[I, -I], [-I, I]] / d``.
- A crease row (mean or per edge) is a weighted sum of dihedral angles; the angle's second
  derivatives are central differences of its analytic gradient (Tamstorf and Grinspun's), vectorised
  over all hinges: 24 gradient evaluations, checked against finite differences of the gradient in the
  tests.
- Joins and pins are linear.

Every block is summed into one fixed sparse pattern by one ``bincount`` (:class:`BlockPattern`).
"""
from __future__ import annotations

import numpy as np

from ..geometry import dihedral

_HINGE_ORDER = (0, 3, 1, 2)  # dihedral()'s gradients (a, b, c, d) in hinge column order (a, d, b, c)


def hinge_angle_gradient(x, hinges):
    """(h,) angles and (h, 12) gradients of the dihedral at hinges (a, d, b, c), columns in hinge order."""
    a, d, b, c = (x[hinges[:, k]] for k in range(4))
    angle, grads = dihedral(a, d, b, c, gradient=True)
    return angle, np.concatenate([grads[k] for k in _HINGE_ORDER], axis=1)


def hinge_angle_hessian(x, hinges, step=None):
    """(h, 12, 12): second derivatives of the dihedral angles, central differences of the analytic gradient."""
    h = len(hinges)
    corners = x[hinges]  # (h, 4, 3)
    if step is None:
        edge = np.linalg.norm(corners[:, 1] - corners[:, 0], axis=1)
        step = 1e-5 * edge
    out = np.empty((h, 12, 12))
    for k in range(12):
        vertex, axis = divmod(k, 3)
        grads = []
        for sign in (1.0, -1.0):
            moved = corners.copy()
            moved[:, vertex, axis] += sign * step
            a, d, b, c = (moved[:, j] for j in range(4))
            _, g = dihedral(a, d, b, c, gradient=True)
            grads.append(np.concatenate([g[j] for j in _HINGE_ORDER], axis=1))
        out[:, k, :] = (grads[0] - grads[1]) / (2.0 * step)[:, None]
    return 0.5 * (out + out.transpose(0, 2, 1))


class BlockPattern:
    """A fixed sparse pattern summed from dense blocks: ``(blocks, dofs) -> CSC data`` by one bincount."""

    def __init__(self, size, dof_sets):
        import scipy.sparse

        rows, cols = [], []
        for dofs in dof_sets:
            k = dofs.shape[1]
            rows.append(np.repeat(dofs, k, axis=1).reshape(-1))
            cols.append(np.tile(dofs, (1, k)).reshape(-1))
        rows.append(np.arange(size))
        cols.append(np.arange(size))
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        # Column-major keys: the CSC order.
        keys = cols.astype(np.int64) * size + rows
        unique, self.inverse = np.unique(keys, return_inverse=True)
        self.size = size
        self.nnz = len(unique)
        self.indices = (unique % size).astype(np.int32)
        counts = np.bincount(unique // size, minlength=size)
        self.indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
        self._csc = scipy.sparse.csc_matrix

    def matrix(self, blocks, diagonal):
        """CSC matrix of the blocks (each (b, k, k), in the order of ``dof_sets``) plus ``diagonal`` (size,)."""
        values = np.concatenate([b.reshape(-1) for b in blocks] + [diagonal])
        data = np.bincount(self.inverse, weights=values, minlength=self.nnz)
        return self._csc((data, self.indices, self.indptr), shape=(self.size, self.size))


class SheetCurvature:
    """Second derivatives of a sheet's bending and conditions, assembled into one fixed sparse pattern.

    ``matrix(x, tension, diagonal)`` is
    ``sum_h w_h (g_h g_h^T + theta_h hess theta_h) + sum_i tension_i hess c_i + diag``:
    the Hessian of ``E / 2 + tension . c`` for the raw conditions ``c`` of
    :class:`curvedit_rhino.sheet.solve.SheetConditions` (the lengths' Hessians are constant, the crease
    rows' are their hinges' dihedral Hessians; joins and pins are linear).
    """

    def __init__(self, sheet, conditions, bending):
        n = len(sheet.vertices_xyz)
        self.n = n
        self.rest = sheet.edges_restlength
        self.m = len(sheet.edges_vertices)
        self.bend_hinges = bending.hinges
        self.bend_weight = bending.root ** 2
        hold = conditions.hold
        self.crease_hinges = sheet.hinges[np.concatenate(hold.crease_hinges)] if hold.crease_hinges \
            else np.zeros((0, 4), dtype=np.int64)
        edge_dofs = (3 * sheet.edges_vertices[:, :, None] + np.arange(3)).reshape(-1, 6)
        bend_dofs = (3 * self.bend_hinges[:, :, None] + np.arange(3)).reshape(-1, 12)
        crease_dofs = (3 * self.crease_hinges[:, :, None] + np.arange(3)).reshape(-1, 12)
        self.pattern = BlockPattern(3 * n, [edge_dofs, bend_dofs, crease_dofs])
        owner, self.crease_weight = hold.edge_rows()
        self.crease_owner = self.m + owner  # the hold rows follow the length rows in the conditions
        self._edge_unit = np.kron(np.array([[1.0, -1.0], [-1.0, 1.0]]), np.eye(3))

    def matrix(self, x, tension, diagonal=0.0):
        """(3n, 3n) CSC at positions x (n, 3) for one weight per condition, ``tension`` (count,)."""
        edge_blocks = (tension[:self.m] / self.rest)[:, None, None] * self._edge_unit
        angle, g = hinge_angle_gradient(x, self.bend_hinges)
        bend = g[:, :, None] * g[:, None, :] + angle[:, None, None] * hinge_angle_hessian(x, self.bend_hinges)
        bend_blocks = self.bend_weight[:, None, None] * bend
        if len(self.crease_hinges):
            factor = tension[self.crease_owner] * self.crease_weight
            crease_blocks = factor[:, None, None] * hinge_angle_hessian(x, self.crease_hinges)
        else:
            crease_blocks = np.zeros((0, 12, 12))
        return self.pattern.matrix((edge_blocks, bend_blocks, crease_blocks), np.broadcast_to(diagonal, (3 * self.n,)))
