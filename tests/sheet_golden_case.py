"""How a sheet model's golden record is made: curvedit fold --model sheet on a sample, the crease angles from user text."""
import io
import json
import tempfile
from pathlib import Path

import rhino3dm as r

from curvedit_rhino.cli import main

HERE = Path(__file__).resolve().parent
SAMPLES = HERE.parent / "samples_3dm"
GOLDEN = HERE / "golden_sheet"
TRIANGLES = "1000"  # small meshes keep the regression fast; the study refines them

#: Samples folded as a shell of this thickness: the isometric solver's ladders do not fold them (docs/sheet_shell.md).
SHELL_THICKNESS = {"sheet_annulus_3creases": "0.006"}


def sheet_samples():
    return sorted(SAMPLES.glob("sheet_*.3dm"))


def args_for(path):
    """Every outline, hole and crease of a sheet sample, by its name."""
    names = sorted(o.Attributes.Name for o in r.File3dm.Read(str(path)).Objects if o.Attributes.Name)
    args = ["--model", "sheet", "--triangles", TRIANGLES, "--defaults", "--json"]
    if path.stem in SHELL_THICKNESS:
        args += ["--shell-thickness", SHELL_THICKNESS[path.stem]]
    for name in names:
        kind = name.split(".")[0]
        if kind in ("outline", "hole", "crease"):
            args += [f"--{kind}", name]
    return args


def fold_sheet_sample(path):
    with tempfile.TemporaryDirectory() as tmp:
        stdout, stderr = io.StringIO(), io.StringIO()
        code = main(["fold", str(path), "-o", str(Path(tmp) / "out.3dm"), *args_for(path)], stdout=stdout,
                    stderr=stderr, stdin=io.StringIO())
        if code != 0:
            raise RuntimeError(f"{path.name}: exit {code}: {stderr.getvalue()}")
        info = json.loads(stdout.getvalue())
    return {
        "sample": path.name,
        "args": args_for(path),
        "triangles": info["triangles"],
        "max_strain": info["max_strain"],
        "bending_energy": info["bending_energy"],
        "angles": info["angles"],
        "crease_angles": [[c[k] for k in ("min", "mean", "max")] for c in info["crease_angles"]],
        "converged": info["converged"],
        "shell_thickness": info["shell_thickness"],
    }
