"""The sheet solver: least bending under isometry and held crease angles, by an augmented Lagrangian.

Minimise the bending ``E(x) = sum_e w_e theta_e^2`` (:class:`curvedit_rhino.terms.HingeBending`)
subject to ``c(x) = 0`` (every edge length, each crease's angle, joins, six pins:
:class:`curvedit_rhino.sheet.solve.SheetConditions`), with each condition
scaled once to a unit gradient at the start (``c~ = c / |grad c|``). The method
of multipliers minimises, for fixed multipliers ``y`` and stiffness ``mu``,

    L(x) = E(x) + y . c~(x) + mu / 2 |c~(x)|^2

by Newton's method with the exact Hessian

    H = grad^2 E + sum_i (y_i + mu c~_i) grad^2 c~_i + mu J~^T J~,

then updates ``y <- y + mu c~`` (or, when the conditions did not fall fast
enough, raises ``mu``). Two things make it work where Gauss-Newton on a
stiffening penalty stalled (docs/sheet_method.md):

- the curvature of the conditions is in ``H``: ``(y_i + mu c~_i)`` is the
  edge's tension, and a compressed flat region has negative curvature out
  of the plane, the buckling the sheet must do. Newton's step follows it;
  a positive definite model (Gauss-Newton) cannot leave that saddle;
- the multipliers carry the conditions to zero at a moderate ``mu``, so the
  systems stay well conditioned (the penalty needed ``mu = 1e16``).

Each Newton step solves the bordered system

    [ H_len + s D    B^T      ] [dx]   [-grad L]
    [ B             -I / mu   ] [ z] = [   0   ]

where ``H_len`` holds the bending and the length conditions (sparse, 12 x 12
and 6 x 6 blocks assembled into a fixed pattern) and ``B`` the crease, join and
pin rows (a crease's mean angle couples all its vertices; bordered, it stays
sparse). SuperLU factors it in symmetric mode without pivoting, so the signs
of its pivots give its inertia: the step is a descent step only when exactly
``rows(B)`` pivots are negative, and otherwise a shift ``s`` (relative to the
diagonal) is raised until they are, as interior-point codes do (IPOPT).
The dihedral angles' second derivatives are central differences of their
analytic gradients, vectorised over all hinges.
"""
from __future__ import annotations

import time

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
        self.diagonal_at = self.inverse[-size:]
        self.sizes = [d.shape[0] * d.shape[1] ** 2 for d in dof_sets]
        self._csc = scipy.sparse.csc_matrix

    def matrix(self, blocks, diagonal):
        """CSC matrix of the blocks (each (b, k, k), in the order of ``dof_sets``) plus ``diagonal`` (size,)."""
        values = np.concatenate([b.reshape(-1) for b in blocks] + [diagonal])
        data = np.bincount(self.inverse, weights=values, minlength=self.nnz)
        return self._csc((data, self.indices, self.indptr), shape=(self.size, self.size))


class Inertia(Exception):
    """The bordered system's inertia is wrong: the Hessian is not positive definite there."""


class Factor:
    """SuperLU of the bordered system [[A, B^T], [B, -I/mu]], with its inertia checked."""

    def __init__(self, A, B, mu, ordering="MMD_AT_PLUS_A"):
        import scipy.sparse
        import scipy.sparse.linalg

        rows = B.shape[0]
        K = scipy.sparse.bmat([[A, B.T], [B, -(1.0 / mu) * scipy.sparse.identity(rows)]], format="csc")
        try:
            self.lu = scipy.sparse.linalg.splu(K, permc_spec=ordering, diag_pivot_thresh=0.0,
                                               options={"SymmetricMode": True})
        except RuntimeError as error:  # an exactly zero pivot
            raise Inertia(str(error)) from None
        pivots = self.lu.U.diagonal()
        negative = int(np.count_nonzero(pivots < 0))
        if negative != rows or not np.all(np.isfinite(pivots)):
            raise Inertia(f"{negative} negative pivots, {rows} expected")
        self.n = A.shape[0]
        self.rows = rows

    def solve(self, rhs):
        return self.lu.solve(np.concatenate([rhs, np.zeros(self.rows)]))[:self.n]


class SheetCurvature:
    """Second derivatives of a sheet's bending and conditions, assembled into one fixed sparse pattern.

    ``matrix(x, tension, bending_weight, diagonal)`` is
    ``bending_weight * (sum_h w_h (g_h g_h^T + theta_h hess theta_h)) + sum_i tension_i hess c_i + diag``:
    the Hessian of ``bending_weight * E / 2 + tension . c`` for the raw conditions ``c`` of
    :class:`curvedit_rhino.sheet.solve.SheetConditions` (the lengths' Hessians are constant, the crease
    rows' are their hinges' dihedral Hessians; joins and pins are linear).
    """

    def __init__(self, sheet, conditions, bending):
        n = len(sheet.vertices_xyz)
        self.n = n
        self.rest = sheet.edges_restlength
        self.m = len(sheet.edges_vertices)
        self.conditions = conditions
        self.bend_hinges = bending.hinges
        self.bend_weight = bending.root ** 2
        hold = conditions.hold
        self.crease_hinges = sheet.hinges[np.concatenate(hold.crease_hinges)] if hold.crease_hinges \
            else np.zeros((0, 4), dtype=np.int64)
        edge_dofs = (3 * sheet.edges_vertices[:, :, None] + np.arange(3)).reshape(-1, 6)
        bend_dofs = (3 * self.bend_hinges[:, :, None] + np.arange(3)).reshape(-1, 12)
        crease_dofs = (3 * self.crease_hinges[:, :, None] + np.arange(3)).reshape(-1, 12)
        self.pattern = BlockPattern(3 * n, [edge_dofs, bend_dofs, crease_dofs])
        if hold.crease_hinges:
            if hold.per_segment:
                owner = np.arange(sum(len(h) for h in hold.crease_hinges))
                weight = hold.sign * np.concatenate(hold.lengths)
            else:
                owner = np.concatenate([np.full(len(h), k) for k, h in enumerate(hold.crease_hinges)])
                weight = np.concatenate([hold.sign * w / np.sum(w) * s for w, s in zip(hold.lengths, hold.scale)])
            self.crease_owner = self.m + owner
            self.crease_weight = weight
        else:
            self.crease_owner = np.zeros(0, dtype=np.int64)
            self.crease_weight = np.zeros(0)
        self._edge_unit = np.kron(np.array([[1.0, -1.0], [-1.0, 1.0]]), np.eye(3))

    def matrix(self, x, tension, bending_weight=1.0, diagonal=0.0, bending_curvature=True):
        edge_blocks = (tension[:self.m] / self.rest)[:, None, None] * self._edge_unit
        angle, g = hinge_angle_gradient(x, self.bend_hinges)
        bend = g[:, :, None] * g[:, None, :]
        if bending_curvature:
            bend = bend + angle[:, None, None] * hinge_angle_hessian(x, self.bend_hinges)
        bend_blocks = (bending_weight * self.bend_weight)[:, None, None] * bend
        if len(self.crease_hinges):
            factor = tension[self.crease_owner] * self.crease_weight
            crease_blocks = factor[:, None, None] * hinge_angle_hessian(x, self.crease_hinges)
        else:
            crease_blocks = np.zeros((0, 12, 12))
        return self.pattern.matrix((edge_blocks, bend_blocks, crease_blocks), np.broadcast_to(diagonal, (3 * self.n,)))


def inertia_factor(K, negative_expected, ordering="MMD_AT_PLUS_A"):
    """SuperLU of a symmetric K (symmetric mode, no pivoting) and whether it has exactly that many negative pivots."""
    import scipy.sparse.linalg

    try:
        lu = scipy.sparse.linalg.splu(K, permc_spec=ordering, diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    except RuntimeError:
        return None, False
    pivots = lu.U.diagonal()
    ok = bool(np.all(np.isfinite(pivots))) and int(np.count_nonzero(pivots < 0)) == negative_expected
    return lu, ok


class AugmentedLagrangian:
    """One sheet's augmented Lagrangian: values, gradients and Newton systems (see the module docstring).

    Parameters
    ----------
    sheet : Sheet
    conditions : SheetConditions
    bending : HingeBending
    """

    def __init__(self, sheet, conditions, bending, x0):
        import scipy.sparse

        self.sheet = sheet
        self.conditions = conditions
        self.bending = bending
        n = len(sheet.vertices_xyz)
        self.n = n
        edges = sheet.edges_vertices
        self.edges = edges
        self.rest = sheet.edges_restlength
        self.m = len(edges)
        self.bend_hinges = bending.hinges
        self.bend_weight = bending.root ** 2
        hold = conditions.hold
        self.hold = hold
        self.crease_hinges = sheet.hinges[np.concatenate(hold.crease_hinges)] if hold.crease_hinges \
            else np.zeros((0, 4), dtype=np.int64)
        edge_dofs = (3 * edges[:, :, None] + np.arange(3)).reshape(-1, 6)
        bend_dofs = (3 * self.bend_hinges[:, :, None] + np.arange(3)).reshape(-1, 12)
        crease_dofs = (3 * self.crease_hinges[:, :, None] + np.arange(3)).reshape(-1, 12)
        self.pattern = BlockPattern(3 * n, [edge_dofs, bend_dofs, crease_dofs])
        # Row scales: each condition divided by its gradient's norm at the start, so that mu is one number.
        J = conditions.jacobian(x0)
        norms = np.sqrt(np.asarray(J.multiply(J).sum(axis=1)).reshape(-1))
        norms[norms == 0] = 1.0
        self.row_scale = 1.0 / norms
        self.lengths = conditions.slices["lengths"]
        self.border = slice(self.m, conditions.count)
        # The hold rows' owner crease and weight per crease edge (the mean's weights), for their curvature.
        if hold.crease_hinges:
            if hold.per_segment:
                owner = np.arange(sum(len(h) for h in hold.crease_hinges))
                weight = hold.sign * np.concatenate(hold.lengths)
            else:
                owner = np.concatenate([np.full(len(h), k) for k, h in enumerate(hold.crease_hinges)])
                weight = np.concatenate([hold.sign * w / np.sum(w) * s for w, s in zip(hold.lengths, hold.scale)])
            self.crease_owner = self.m + owner
            self.crease_weight = weight
        else:
            self.crease_owner = np.zeros(0, dtype=np.int64)
            self.crease_weight = np.zeros(0)
        self._eye_blocks = np.kron(np.array([[1.0, -1.0], [-1.0, 1.0]]), np.eye(3))
        self._sparse = scipy.sparse

    def scaled_residual(self, x):
        return self.conditions.residual(x) * self.row_scale

    def value(self, x, y, mu):
        c = self.scaled_residual(x)
        return self.bending.energy(x) + float(y @ c) + 0.5 * mu * float(c @ c), c

    def jacobian(self, x):
        return self._sparse.diags(self.row_scale) @ self.conditions.jacobian(x)

    def gradient(self, x, y, mu, c=None):
        """(3n,) gradient of L and the scaled residual."""
        c = self.scaled_residual(x) if c is None else c
        J = self.jacobian(x)
        b = self.bending.residual(x)
        g = 2.0 * (self.bending.jacobian(x).T @ b) if len(b) else np.zeros(3 * self.n)
        return g + J.T @ (y + mu * c), c, J

    def hessian_parts(self, x, y, mu, c, J):
        """(A, B): the sparse block part (bending, lengths) and the bordered rows' Jacobian."""
        tension = y + mu * c  # the multiplier estimate of each condition
        # Lengths: mu g g^T + tension * (1 / d^2) [[I, -I], [-I, I]] (their residual is quadratic), scaled.
        s = self.row_scale[self.lengths]
        grad = self.conditions.lengths.gradient_blocks(x) * s[:, None]  # (m, 6)
        edge_blocks = mu * grad[:, :, None] * grad[:, None, :]
        edge_blocks += (tension[self.lengths] * s / self.rest)[:, None, None] * self._eye_blocks
        # Bending: 2 w (grad theta grad theta^T + theta hess theta).
        angle, gtheta = hinge_angle_gradient(x, self.bend_hinges)
        htheta = hinge_angle_hessian(x, self.bend_hinges)
        w = self.bend_weight
        bend_blocks = 2.0 * w[:, None, None] * (gtheta[:, :, None] * gtheta[:, None, :] + angle[:, None, None] * htheta)
        # Crease rows: their tension times their curvature (their mu J^T J is in the border).
        if len(self.crease_hinges):
            factor = tension[self.crease_owner] * self.row_scale[self.crease_owner] * self.crease_weight
            crease_blocks = factor[:, None, None] * hinge_angle_hessian(x, self.crease_hinges)
        else:
            crease_blocks = np.zeros((0, 12, 12))
        B = J[self.border]
        return (edge_blocks, bend_blocks, crease_blocks), B

    def diagonal_scale(self, blocks):
        diag = np.zeros(3 * self.n)
        A = self.pattern.matrix(blocks, diag)
        return np.abs(A.diagonal())


def solve_augmented(sheet, conditions, bending, x, monitor, targets_for, *, fractions, tol_strain, rtol_gradient,
                    mu_start=1e3, mu_max=1e10, max_newton=200, ordering="MMD_AT_PLUS_A", trace=None, stats=None):
    """Fold by the method of multipliers along the angle fractions; returns (x, reason or None, info dict).

    ``targets_for(fraction)`` sets the crease targets. ``reason`` is None when converged.
    """
    from ..solvers.stops import STALLED

    stats = {} if stats is None else stats
    stats.setdefault("iterations", 0)
    stats.setdefault("factor_seconds", 0.0)
    lagrangian = AugmentedLagrangian(sheet, conditions, bending, x)
    count = conditions.count
    y = np.zeros(count)
    scale_strain = conditions.scale
    row_scale = lagrangian.row_scale

    def strain_of(c):  # scaled residual -> dimensionless errors (strains, radians)
        return float(np.abs(c / row_scale / scale_strain).max()) if len(c) else 0.0

    shift_state = [0.0]
    info = {"outer": 0}
    blocks, _ = lagrangian.hessian_parts(x, y, 1.0, lagrangian.scaled_residual(x), lagrangian.jacobian(x))
    # mu relative to the bending's curvature (its mean diagonal over the dofs it reaches).
    diag = lagrangian.diagonal_scale((np.zeros_like(blocks[0]), blocks[1], np.zeros_like(blocks[2])))
    h_scale = float(diag[diag > 0].mean()) if np.any(diag > 0) else 1.0
    mu = mu_start * h_scale
    for stage, fraction in enumerate(fractions):
        targets_for(fraction)
        last_stage = stage == len(fractions) - 1
        monitor.new_stage()
        tol_c = tol_strain if last_stage else 1e-5
        tol_g = rtol_gradient if last_stage else 1e-3
        omega = 1e-2  # inner tolerance on the gradient of L, relative to its start
        previous = strain_of(lagrangian.scaled_residual(x))
        for outer in range(80):
            x, reason, g_norm = _newton(lagrangian, x, y, mu, omega, monitor, stats, max_newton, ordering, trace,
                                        shift_state, h_scale)
            if reason is not None:
                return x, reason, info
            c = lagrangian.scaled_residual(x)
            error = strain_of(c)
            y = y + mu * c
            # The Lagrangian's gradient with the updated multipliers, against the bending's own.
            g_bend = 2.0 * (bending.jacobian(x).T @ bending.residual(x)) if len(bending.hinges) else np.zeros(1)
            g_lag = float(np.abs(g_bend + lagrangian.jacobian(x).T @ y).max())
            g_rel = g_lag / max(float(np.abs(g_bend).max()), 1e-300)
            info["outer"] += 1
            if trace is not None:
                trace("outer", {"fraction": fraction, "mu": mu / h_scale, "strain": error, "gradient": g_rel,
                                "bending": bending.energy(x), "factorisations": stats["iterations"]})
            if error <= tol_c and g_rel <= tol_g:
                break
            if error > 0.25 * previous and mu < mu_max * h_scale:
                mu *= 10.0
            previous = error
            omega = max(omega * 0.1, 1e-10)
        else:
            return x, STALLED, info
    info["mu"] = mu / h_scale
    info["gradient"] = g_rel
    info["multipliers"] = y
    return x, None, info


def _newton(lagrangian, x, y, mu, omega, monitor, stats, max_steps, ordering, trace, shift_state, h_scale):
    """Newton's method on L(., y, mu) with inertia-corrected steps and an Armijo line search."""
    value, c = lagrangian.value(x, y, mu)
    g0 = None
    for step in range(max_steps):
        g, c, J = lagrangian.gradient(x, y, mu, c)
        g_norm = float(np.abs(g).max())
        if g0 is None:
            g0 = max(g_norm, 1e-300)
        reason = monitor.check(x, final=False)
        if reason is not None:
            return x, reason, g_norm
        if g_norm <= omega * g0 and step > 0:
            return x, None, g_norm
        blocks, B = lagrangian.hessian_parts(x, y, mu, c, J)
        # The shift is measured against the bending's curvature: against the stiff length terms it
        # would freeze the soft (bending) directions, the ones the sheet moves along.
        scale = h_scale
        shift = shift_state[0]
        tic = time.perf_counter()
        factor = None
        for _ in range(40):
            A = lagrangian.pattern.matrix(blocks, np.full(3 * lagrangian.n, shift * scale + 1e-12 * scale))
            stats["iterations"] += 1
            try:
                factor = Factor(A, B, mu, ordering)
                break
            except Inertia:
                shift = max(1e-4, shift * 8.0)
        stats["factor_seconds"] += time.perf_counter() - tic
        shift_state[0] = shift / 3.0 if shift > 1e-4 else 0.0
        if factor is None:
            return x, "stalled", g_norm
        dx = factor.solve(-g)
        slope = float(g @ dx)
        alpha = 1.0
        accepted = False
        for _ in range(30):
            trial = x + alpha * dx.reshape(-1, 3)
            v_trial, c_trial = lagrangian.value(trial, y, mu)
            if np.isfinite(v_trial) and v_trial <= value + 1e-4 * alpha * slope:
                accepted = True
                break
            alpha *= 0.5
        if trace is not None:
            trace("newton", {"value": value, "gradient": g_norm, "alpha": alpha if accepted else 0.0,
                             "shift": shift, "strain": monitor.last})
        if not accepted:
            return x, None, g_norm
        x, value, c = trial, v_trial, c_trial
    return x, None, g_norm
