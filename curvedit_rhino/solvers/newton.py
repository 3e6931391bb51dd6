"""Damped Gauss-Newton projection onto the isometric configurations.

With both diagonals, each grid cell is four points with six distances; at a
planar cell those six are linearly dependent, so the Jacobian of the paper's
length conditions loses one rank per cell at every solution and every
first-order method crawls there. This solver keeps four edges and one
diagonal per cell and adds one planarity condition instead of the second
diagonal: the same solutions nearby (a planar cell with five of its lengths
has the sixth), and a Jacobian of full row rank.

The network is a mechanism (one degree of freedom per fold, plus rigid
motions), so the conditions do not fix a unique form. Each step is the
minimum-norm correction ``dx = -J^T (J J^T + mu I)^-1 r``: it moves the
particles as little as possible, so the result is the isometric form nearest
to the folded start, and rigid motions never drift. ``mu`` is a
Levenberg-Marquardt damping, large far away and on kinked fold curves, zero
near the answer, where convergence is quadratic.

Constraints are numbered column by column, so ``J J^T`` is banded (about
twice the conditions per column) and its Cholesky factor costs O(n).

Large fold angles are reached by continuation: the fold is applied in steps of
at most ``step_degrees``, each one projected before the next. The result is
placed where it best fits the folded start (rigid motions are free).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse

from .. import fold as folding
from ..network import ANTIDIAGONAL
from . import CONVERGED, DIVERGED, MAX_ITERATIONS, MAX_SECONDS, STALLED, Monitor


class Conditions:
    """Full-rank isometry conditions of a network, numbered for a banded J J^T.

    Residuals, each scaled so that its gradient has norm about 1 (the
    minimum-norm step does not depend on the scaling, the conditioning does):

    - length, for rows, columns and one diagonal: ``(|e|^2 - d^2) / (2 d)``;
    - planarity, per cell: ``det[b - a, c - a, d - a]`` over its flat gradient norm;
    - held angles (optional): mean crease angle minus its target, radians.
    """

    def __init__(self, network, fixed=None, held_angles=None):
        self.network = network
        columns = network.grid_shape[1]
        keep = network.edges_kind != ANTIDIAGONAL
        self.edges = network.edges_vertices[keep]
        self.rest = network.edges_restlength[keep]
        self.cells = network.cells_vertices
        n_len, n_cell = len(self.edges), len(self.cells)
        self.count = n_len + n_cell

        # Order conditions by the lowest grid column they touch: J J^T banded.
        edge_col = np.minimum(self.edges[:, 0] % columns, self.edges[:, 1] % columns)
        cell_col = self.cells[:, 0] % columns
        order = np.argsort(np.concatenate([edge_col, cell_col]), kind="stable")
        position = np.empty(self.count, dtype=np.int64)
        position[order] = np.arange(self.count)
        self.row_len, self.row_cell = position[:n_len], position[n_len:]

        # Sparsity of J: 6 entries per length, 12 per planarity condition.
        self.n_var = 3 * len(network.vertices_xyz)
        xyz = np.arange(3)
        len_cols = np.concatenate([3 * self.edges[:, :1] + xyz, 3 * self.edges[:, 1:] + xyz], axis=1)
        cell_cols = (3 * self.cells[:, :, None] + xyz).reshape(n_cell, 12)
        self.J_rows = np.concatenate([np.repeat(self.row_len, 6), np.repeat(self.row_cell, 12)])
        self.J_cols = np.concatenate([len_cols.ravel(), cell_cols.ravel()])
        self.free = None
        if fixed is not None and np.any(fixed):
            self.free = ~np.repeat(fixed, 3)[self.J_cols]
        flat = network.vertices_xyz
        self.cell_scale = 1.0 / np.linalg.norm(self._planarity_gradient(flat), axis=1)
        # Lengths that make each residual dimensionless (a strain), for the merit.
        self.length_scale = np.empty(self.count)
        self.length_scale[self.row_len] = self.rest
        self.length_scale[self.row_cell] = np.linalg.norm(flat[self.cells[:, 3]] - flat[self.cells[:, 0]], axis=1)
        self.held = held_angles

    def _planarity_gradient(self, x):
        a, b, c, d = (x[self.cells[:, k]] for k in range(4))
        gb = np.cross(c - a, d - a)
        gc = np.cross(d - a, b - a)
        gd = np.cross(b - a, c - a)
        return np.concatenate([-(gb + gc + gd), gb, gc, gd], axis=1)

    def residual(self, x):
        r = np.empty(self.count)
        e = x[self.edges[:, 1]] - x[self.edges[:, 0]]
        r[self.row_len] = (np.einsum("ij,ij->i", e, e) - self.rest**2) / (2.0 * self.rest)
        a, b, c, d = (x[self.cells[:, k]] for k in range(4))
        r[self.row_cell] = np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)) * self.cell_scale
        return r

    def jacobian(self, x):
        e = (x[self.edges[:, 1]] - x[self.edges[:, 0]]) / self.rest[:, None]
        len_data = np.concatenate([-e, e], axis=1).ravel()
        cell_data = (self._planarity_gradient(x) * self.cell_scale[:, None]).ravel()
        data = np.concatenate([len_data, cell_data])
        if self.free is not None:
            data = data * self.free
        return scipy.sparse.csr_matrix((data, (self.J_rows, self.J_cols)), shape=(self.count, self.n_var))


def _banded_normal_solve(J, r, mu):
    """Solve (J J^T + mu I) y = r by banded Cholesky; None if not positive definite."""
    A = (J @ J.T).tocoo()
    upper = A.col >= A.row
    rows, cols, vals = A.row[upper], A.col[upper], A.data[upper]
    u = int((cols - rows).max()) if len(rows) else 0
    ab = np.zeros((u + 1, A.shape[0]))
    ab[u + rows - cols, cols] = vals
    ab[u] += mu
    try:
        return scipy.linalg.solveh_banded(ab, r, lower=False, check_finite=False)
    except (np.linalg.LinAlgError, ValueError):
        return None


def project(conditions, x, monitor, *, tol_merit, final, mu0=1e-6, max_tries=12):
    """Damped minimum-norm Gauss-Newton iterations from ``x``.

    Returns the positions and a stop reason (``None`` when an intermediate
    stage reached ``tol_merit`` and the caller should go on).
    """
    r = conditions.residual(x)
    merit = float(np.abs(r / conditions.length_scale).max())
    mu = mu0
    while True:
        reason = monitor.check(x, final=final)
        if reason is not None:
            return x, reason
        if not final and merit <= tol_merit:
            return x, None
        J = conditions.jacobian(x)
        for _ in range(max_tries):
            y = _banded_normal_solve(J, r, mu)
            if y is None:
                mu = max(mu * 10.0, 1e-12)
                continue
            dx = -(J.T @ y).reshape(-1, 3)
            trial = x + dx
            r_trial = conditions.residual(trial)
            if np.all(np.isfinite(r_trial)) and np.linalg.norm(r_trial) < np.linalg.norm(r):
                x, r = trial, r_trial
                merit = float(np.abs(r / conditions.length_scale).max())
                mu = mu / 10.0 if mu > 1e-14 else 0.0
                break
            mu = max(mu * 10.0, 1e-8)
        else:
            # No damping made progress: at the precision floor or stuck.
            if monitor.last is not None and monitor.last <= monitor.tol_strain:
                return x, CONVERGED
            return x, STALLED


def solve(problem, *, tol_strain, max_iterations, max_seconds, step_degrees=45.0, record_every=1):
    """Project the folded start onto the isometric configurations.

    Parameters
    ----------
    problem : FoldProblem
    tol_strain : float
        Stop when the largest relative length error of every spring of the
        paper's network (both diagonals included) is below this.
    max_iterations, max_seconds : caps, over all continuation steps.
    step_degrees : float
        Largest fold increment per continuation step.

    Returns
    -------
    SolveResult
    """
    network = problem.network
    conditions = Conditions(network, fixed=problem.fixed)
    monitor = Monitor(network, tol_strain=tol_strain, max_iterations=max_iterations,
                      max_seconds=max_seconds, record_every=record_every)
    angles = np.asarray(problem.angles, dtype=float)
    steps = max(1, int(np.ceil(np.abs(angles).max() / step_degrees))) if len(angles) else 1
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        if steps == 1:
            x = problem.start.copy()
        else:
            x = folding.fold_start(network, angles / steps)
        for step in range(1, steps + 1):
            final = step == steps
            x, reason = project(conditions, x, monitor, tol_merit=1e-6, final=final)
            if reason is not None:
                break
            x = folding.refold(network, x, angles / steps)
            monitor.new_stage()
    if problem.fixed is None or not np.any(problem.fixed):
        x = align_rigidly(x, problem.start)
    return monitor.result(x, reason, steps=steps)


def align_rigidly(x, target):
    """Move ``x`` rigidly to best fit ``target`` (Kabsch).

    The conditions leave rigid motions free, and which diagonal each cell keeps
    tilts the steps' rounding one way or the other; placing the result where
    it best fits the folded start makes it independent of the numbering.
    """
    xc, tc = x.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((x - xc).T @ (target - tc))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    rotation = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return (x - xc) @ rotation.T + tc


__all__ = ["solve", "Conditions", "CONVERGED", "DIVERGED", "MAX_ITERATIONS", "MAX_SECONDS"]
