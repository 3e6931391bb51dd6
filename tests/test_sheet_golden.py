"""Regression of the sheet model on its sample drawings (samples_3dm/sheet_*.3dm) against golden JSON.

Regenerate only with scripts/regenerate_sheet_golden.py, and explain why in the commit.
Tolerances: the same triangulation (Triangle is deterministic), every length kept
(strain <= 1e-9; a shell's strain, the sample folded as one, within 1e-3 relative),
each crease's mean angle held (1e-6 degrees), the reached
minimum and maximum and the bending energy within 1e-3 relative (the form is the
solver's least-bending one; a different path may end a hair away).
"""
import json

import numpy as np
import pytest

from sheet_golden_case import GOLDEN, fold_sheet_sample, sheet_samples

CASES = [p.stem for p in sheet_samples()]


def test_every_sheet_sample_has_a_golden_file():
    assert CASES and sorted(p.stem for p in GOLDEN.glob("*.json")) == CASES


@pytest.mark.parametrize("name", CASES)
def test_sheet_sample_matches_golden(name, samples):
    golden = json.loads((GOLDEN / f"{name}.json").read_text())
    record = fold_sheet_sample(samples / f"{name}.3dm")
    assert record["converged"]
    if golden.get("shell_thickness") is None:
        assert record["max_strain"] <= 1e-9
    else:  # a shell stretches: its strain is part of the answer
        assert record["shell_thickness"] == golden["shell_thickness"]
        assert np.isclose(record["max_strain"], golden["max_strain"], rtol=1e-3)
    assert record["triangles"] == golden["triangles"]
    got, expected = np.array(record["crease_angles"]), np.array(golden["crease_angles"])
    assert np.allclose(got[:, 1], expected[:, 1], atol=1e-6)
    assert np.allclose(got[:, [0, 2]], expected[:, [0, 2]], rtol=1e-3, atol=1e-3)
    assert np.isclose(record["bending_energy"], golden["bending_energy"], rtol=1e-3)
