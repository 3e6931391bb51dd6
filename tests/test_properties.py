"""Property-based tests over random valid curve triples (hypothesis, derandomised).

Results are isometric to the flat division, invariant under rigid motions,
reversed curve directions and uniform scaling.
"""
import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from curvedit_rhino import InputError, fold_polylines

SETTINGS = settings(max_examples=20, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


@st.composite
def drawings(draw):
    length = draw(st.floats(2.0, 50.0))
    gap1 = draw(st.floats(0.1, 1.0)) * length / 3
    gap2 = draw(st.floats(0.1, 1.0)) * length / 3
    limit = 0.3 * min(gap1, gap2)
    sags = [draw(st.floats(-limit, limit)) for _ in range(3)]
    waves = draw(st.sampled_from([0.5, 1.0]))
    s = np.linspace(0.0, 1.0, 300)
    ys = [0.0, gap1, gap1 + gap2]
    curves = [np.column_stack([length * s, y + sag * np.sin(2 * np.pi * waves * s), 0 * s]) for y, sag in zip(ys, sags)]
    divisions = draw(st.integers(2, 24))
    angle = draw(st.floats(-150.0, 150.0).filter(lambda a: abs(a) > 1.0))
    return curves, divisions, angle


def fold(curves, divisions, angle):
    try:
        return fold_polylines(curves, divisions=divisions, angle=angle)
    except InputError:
        assume(False)


def rotation(seed):
    rng = np.random.default_rng(seed)
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


@SETTINGS
@given(drawings())
def test_isometric_to_the_flat_division(drawing):
    result = fold(*drawing)
    assert result.converged
    assert np.abs(result.strains).max() <= 1e-9


@SETTINGS
@given(drawings(), st.integers(0, 2**32 - 1))
def test_rigid_motion_invariance(drawing, seed):
    curves, divisions, angle = drawing
    base = fold(curves, divisions, angle)
    rot, shift = rotation(seed), np.random.default_rng(seed).uniform(-100, 100, 3)
    moved_curves = [c @ rot.T + shift for c in curves]
    # The plane's normal is oriented by convention (positive Z, ...): where the
    # motion turns it over, the same fold is the opposite angle.
    flip = np.dot(np.array([0.0, 0.0, 1.0]) @ rot.T, [0, 0, 1]) < 0
    if abs(np.dot(np.array([0.0, 0.0, 1.0]) @ rot.T, [0, 0, 1])) < 1e-6:
        assume(False)
    moved = fold(moved_curves, divisions, -angle if flip else angle)
    assert np.allclose(moved.positions, base.positions @ rot.T + shift, atol=1e-6 * np.ptp(base.flat))


@SETTINGS
@given(drawings())
def test_reversed_edges_change_nothing(drawing):
    curves, divisions, angle = drawing
    base = fold(curves, divisions, angle)
    flipped = fold([curves[0][::-1], curves[1], curves[2][::-1]], divisions, angle)
    assert np.allclose(flipped.positions, base.positions, atol=1e-9 * np.ptp(base.flat))


@SETTINGS
@given(drawings(), st.sampled_from([1e-3, 0.1, 1e3]))
def test_uniform_scaling(drawing, scale):
    curves, divisions, angle = drawing
    base = fold(curves, divisions, angle)
    scaled = fold([c * scale for c in curves], divisions, angle)
    assert np.allclose(scaled.positions / scale, base.positions, atol=1e-7 * np.ptp(base.flat))
