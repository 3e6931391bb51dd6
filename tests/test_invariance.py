"""Invariance: rigid motions, reversed curve directions, uniform scaling."""
import numpy as np
import pytest

from curvedit_rhino import fold_polylines
from drawings import bows


def random_rotation(rng):
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_rigid_motion_moves_the_result_rigidly(seed):
    rng = np.random.default_rng(seed)
    rot, shift = random_rotation(rng), rng.uniform(-100, 100, 3)
    base = fold_polylines(bows(), divisions=14, angle=70)
    moved_curves = [c @ rot.T + shift for c in bows()]
    moved = fold_polylines(moved_curves, divisions=14, angle=70)
    assert moved.converged
    # The plane normal convention may flip the lifted side: compare with the
    # mirrored fold where the moved normal points the other way.
    normal = np.array([0, 0, 1.0]) @ rot.T
    sign = 1.0 if np.dot(normal, moved.network.normal) > 0 else -1.0
    if sign < 0:
        moved = fold_polylines(moved_curves, divisions=14, angle=-70)
    assert np.allclose(moved.positions, base.positions @ rot.T + shift, atol=1e-7)
    reached = np.array(moved.crease_angle) if sign > 0 else -np.array(moved.crease_angle)[::-1]
    assert np.allclose(reached, base.crease_angle, atol=1e-6)


def test_reversed_curves_give_the_same_network():
    base = fold_polylines(bows(), divisions=14, angle=70)
    e1, f, e2 = bows()
    flipped = fold_polylines([e1[::-1], f, e2[::-1]], divisions=14, angle=70)
    assert flipped.reversed == [True, False, True]
    assert np.allclose(flipped.positions, base.positions, atol=1e-9)


def test_reversed_fold_curve_mirrors_the_numbering_only():
    base = fold_polylines(bows(), divisions=14, angle=70)
    e1, f, e2 = bows()
    flipped = fold_polylines([e1, f[::-1], e2], divisions=14, angle=70)
    grid = flipped.network.rows(flipped.positions)[:, ::-1].reshape(-1, 3)
    assert np.allclose(grid, base.positions, atol=1e-7)


@pytest.mark.parametrize("scale", [1e-3, 1e3])
def test_uniform_scaling(scale):
    base = fold_polylines(bows(), divisions=14, angle=70)
    scaled = fold_polylines([c * scale for c in bows()], divisions=14, angle=70)
    assert scaled.converged and scaled.max_strain < 1e-9
    assert np.allclose(scaled.positions / scale, base.positions, atol=1e-7)
