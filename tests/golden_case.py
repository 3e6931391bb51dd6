"""How a golden record is made: the fold command on a sample, default answers."""
import io
import json
import tempfile
from pathlib import Path

import rhino3dm as r

from curvedit_rhino.cli import main

HERE = Path(__file__).resolve().parent
SAMPLES = HERE.parent / "samples_3dm"
GOLDEN = HERE / "golden"
ARGS = ("--edge1", "edge1", "--fold", "fold", "--edge2", "edge2", "--divisions", "20", "--angle", "60", "--json")


def fold_sample(path):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.3dm"
        stdout, stderr = io.StringIO(), io.StringIO()
        code = main(["fold", str(path), "-o", str(out), *ARGS], stdout=stdout, stderr=stderr, stdin=io.StringIO())
        if code != 0:
            raise RuntimeError(f"{path.name}: exit {code}: {stderr.getvalue()}")
        info = json.loads(stdout.getvalue())
        model = r.File3dm.Read(str(out))
        rows = {}
        for obj in model.Objects:
            if obj.Attributes.GetUserString("curvedit.role") == "row":
                g = obj.Geometry
                rows[int(obj.Attributes.GetUserString("curvedit.index"))] = [
                    [g.Point(i).X, g.Point(i).Y, g.Point(i).Z] for i in range(g.PointCount)
                ]
    return {
        "sample": path.name,
        "args": list(ARGS),
        "rows": [rows[i] for i in sorted(rows)],
        "max_strain": info["max_strain"],
        "crease_angle": [info["crease_angle"][k] for k in ("min", "mean", "max")],
        "converged": info["converged"],
    }
