#! python3
# r: curvedit-rhino
"""CURVED.IT as a Grasshopper script component (Rhino 8).

Inputs (set their names on the component): curves (list access, in order:
edge curve, fold curve(s), edge curve), divisions (int), angle (float, or a
list with one per fold), solver (str, "newton"), hold (bool).
Outputs: rows, columns (polylines), max_strain, converged, crease_angle.
"""
import Rhino.Geometry as rg
import scriptcontext as sc

from curvedit_rhino.errors import CurveditError
from curvedit_rhino.grasshopper import solve_component

rows = columns = max_strain = converged = crease_angle = None
try:
    out = solve_component(curves, divisions or 20, angle if angle is not None else 60.0,  # noqa: F821
                          solver or "newton", sc.doc.ModelAbsoluteTolerance, bool(hold))  # noqa: F821
    rows = [rg.Polyline([rg.Point3d(*p) for p in row]) for row in out["rows"]]
    columns = [rg.Polyline([rg.Point3d(*p) for p in col]) for col in out["columns"]]
    max_strain, converged, crease_angle = out["max_strain"], out["converged"], list(out["crease_angle"])
    if not converged:
        ghenv.Component.AddRuntimeMessage(ghenv.Component.RuntimeMessageLevel.Warning, out["message"])  # noqa: F821
except CurveditError as error:
    ghenv.Component.AddRuntimeMessage(ghenv.Component.RuntimeMessageLevel.Error, str(error))  # noqa: F821
