"""One tolerance object, relative to the model's size and its absolute tolerance.

Geometry comparisons (is a curve closed, planar, do two curves touch) take a
length tolerance; solvers take a dimensionless strain tolerance. Both live here
so that a millimetre drawing and a metre drawing of the same shape behave alike.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Relative size below which two lengths are the same, when the document gives
#: no absolute tolerance or gives one that is coarse for a small model.
RELATIVE_LENGTH = 1e-7


@dataclass(frozen=True)
class Tolerance:
    """Length tolerance of one drawing.

    Parameters
    ----------
    size : float
        Size of the model: the diagonal of the curves' bounding box.
    absolute : float, optional
        The document's absolute tolerance in model units (Rhino's default is
        0.001). ``None`` when the data came without a document.

    Examples
    --------
    >>> tol = Tolerance(size=1000.0, absolute=0.001)
    >>> round(tol.length, 12), tol.planarity
    (0.0001, 0.001)
    """

    size: float
    absolute: float | None = None

    @property
    def length(self) -> float:
        """Two points closer than this are the same point.

        The smaller of the document's absolute tolerance and 1e-7 of the size,
        never below 1e-12 of the size (what doubles can still resolve).
        """
        relative = RELATIVE_LENGTH * self.size
        value = relative if self.absolute is None else min(self.absolute, relative)
        return max(value, 1e-12 * self.size, np.finfo(float).tiny)

    @property
    def planarity(self) -> float:
        """Largest distance from the drawing's plane that still counts as in it.

        The document's absolute tolerance where there is one (never below what
        doubles resolve at this size), else 1e-6 of the size.
        """
        if self.absolute is None:
            return 1e-6 * self.size
        return max(self.absolute, 1e-9 * self.size)

    @property
    def sampling(self) -> float:
        """Largest gap allowed between a curve and its dense sample polyline."""
        return 0.01 * self.length if self.absolute is None else min(0.1 * self.absolute, 1e-6 * self.size)

    @classmethod
    def of_points(cls, points, absolute=None) -> "Tolerance":
        """Tolerance for a model made of these points, (n, 3) float."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        size = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
        return cls(size=size if size > 0 else 1.0, absolute=absolute)
