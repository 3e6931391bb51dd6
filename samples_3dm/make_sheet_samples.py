"""Generate the sheet model's sample drawings in this folder.

    python samples_3dm/make_sheet_samples.py [SAMPLE ...]

With sample names (``sheet_bean``), only those are written.

Each drawing has closed polylines named ``outline`` (``outline.1``,
``outline.2`` for several pieces) and ``hole``, and creases named
``crease.1``, ``crease.2``, ... with the user text ``curvedit.angle`` (degrees,
positive valley) on each, on a layer "Sheet". The shapes are those of the
sheet model's tests (``tests/sheet_drawings.py``). Deterministic: the ids
come from a seeded generator.
"""
from __future__ import annotations

import random
import sys
import uuid
from pathlib import Path

import rhino3dm as r

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

import sheet_drawings as sd


def polyline(points):
    pl = r.Polyline(0)
    for p in points:
        pl.Add(float(p[0]), float(p[1]), float(p[2]))
    return r.PolylineCurve(pl)


def write(name, drawing):
    model = r.File3dm()
    model.Settings.ModelUnitSystem = r.UnitSystem.Meters
    model.Settings.ModelAbsoluteTolerance = 0.001
    rng = random.Random(name)
    layer = r.Layer()
    layer.Name = "Sheet"
    layer.Color = (0, 0, 0, 255)
    index = model.Layers.Add(layer)

    def add(points, label, user_text=None):
        attributes = r.ObjectAttributes()
        attributes.LayerIndex = index
        attributes.Name = label
        attributes.Id = uuid.UUID(int=rng.getrandbits(128))
        for key, value in (user_text or {}).items():
            attributes.SetUserString(key, str(value))
        model.Objects.AddCurve(polyline(points), attributes)

    outlines = drawing["outlines"]
    for k, outline in enumerate(outlines, 1):
        add(outline, "outline" if len(outlines) == 1 else f"outline.{k}")
    for k, hole in enumerate(drawing["holes"], 1):
        add(hole, "hole" if len(drawing["holes"]) == 1 else f"hole.{k}")
    for k, (crease, angle) in enumerate(zip(drawing["creases"], drawing["angles"]), 1):
        add(crease, f"crease.{k}", {"curvedit.angle": f"{angle:g}"})
    path = HERE / f"{name}.3dm"
    if not model.Write(str(path), 7):
        raise SystemExit(f"could not write {path}")
    return path


SAMPLES = {
    "sheet_annulus_1crease": lambda: sd.annulus(1),
    "sheet_annulus_2creases": lambda: sd.annulus(2),
    "sheet_annulus_3creases": lambda: sd.annulus(3),
    "sheet_bean": sd.bean,
    "sheet_fan": sd.fan,
    "sheet_ellipse": sd.ellipse,
    "sheet_strip": sd.strip,
    "sheet_two_pieces": sd.two_pieces,
}

if __name__ == "__main__":
    # Names on the command line write only those samples (the others' ids and bytes stay as they are).
    unknown = sorted(set(sys.argv[1:]) - set(SAMPLES))
    if unknown:
        raise SystemExit(f"unknown sample {unknown[0]}: one of {', '.join(SAMPLES)}")
    for name in sys.argv[1:] or SAMPLES:
        print(write(name, SAMPLES[name]()))
