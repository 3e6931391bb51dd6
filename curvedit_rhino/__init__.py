"""curvedit-rhino: CURVED.IT curved folding, headless, against Rhino .3dm files.

The numerical core (this package minus :mod:`curvedit_rhino.rhino_io`) needs
numpy and scipy only; rhino3dm is imported by the adapter alone.
"""
from .api import FoldResult, fold_polylines
from .errors import CancelledError, CurveditError, InputError, NotConvergedError

__version__ = "0.1.0"

__all__ = [
    "fold_polylines",
    "FoldResult",
    "CurveditError",
    "InputError",
    "NotConvergedError",
    "CancelledError",
    "__version__",
]
