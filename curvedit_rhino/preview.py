"""A picture of a folded network (needs the ``plot`` extra: matplotlib).

The panels between neighbouring rows are shaded by their facing to a light,
or coloured by the strain of their springs; the rows and columns are drawn
over them.
"""
from __future__ import annotations

import numpy as np

from .errors import CurveditError


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise CurveditError(
            "this needs matplotlib: pip install 'curvedit-rhino[plot]' (or pip install matplotlib)"
        ) from None
    return plt


def render_grids(grids, path, *, strains=None, title=None, size=(8, 6), dpi=120, elevation=28, azimuth=-60):
    """Render folded grids to a PNG.

    Parameters
    ----------
    grids : list of (rows, columns, 3) float
    path : str or Path
    strains : list of (rows - 1, columns - 1) float, optional
        Per panel; colours the panels instead of shading them.
    """
    plt = _pyplot()
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=size, dpi=dpi)
    ax = fig.add_subplot(projection="3d")
    light = np.array([0.3, -0.5, 0.8])
    light /= np.linalg.norm(light)
    everything = np.concatenate([g.reshape(-1, 3) for g in grids])
    mappable = None
    for k, grid in enumerate(grids):
        a, b, c, d = grid[:-1, :-1], grid[:-1, 1:], grid[1:, 1:], grid[1:, :-1]
        quads = np.stack([a, b, c, d], axis=2).reshape(-1, 4, 3)
        normal = np.cross(quads[:, 2] - quads[:, 0], quads[:, 3] - quads[:, 1])
        normal /= np.maximum(np.linalg.norm(normal, axis=1), 1e-300)[:, None]
        if strains is not None:
            values = np.abs(np.asarray(strains[k])).ravel()
            cmap = plt.get_cmap("viridis")
            top = max(values.max(), 1e-300)
            colours = cmap(values / top)
            mappable = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, top))
        else:
            shade = 0.35 + 0.65 * np.abs(normal @ light)
            colours = np.column_stack([0.95 * shade, 0.75 * shade, 0.45 * shade, np.ones_like(shade)])
        ax.add_collection3d(Poly3DCollection(quads, facecolors=colours, edgecolors="none"))
        for row in grid:
            ax.plot(*row.T, color="#333333", linewidth=0.9)
        for column in grid.transpose(1, 0, 2):
            ax.plot(*column.T, color="#555555", linewidth=0.5)
    low, high = everything.min(axis=0), everything.max(axis=0)
    # Equal scale on the three axes, the box no larger than the form.
    extent = np.maximum(high - low, 0.05 * (high - low).max())
    centre = 0.5 * (low + high)
    ax.set_xlim(centre[0] - extent[0] / 2, centre[0] + extent[0] / 2)
    ax.set_ylim(centre[1] - extent[1] / 2, centre[1] + extent[1] / 2)
    ax.set_zlim(centre[2] - extent[2] / 2, centre[2] + extent[2] / 2)
    ax.view_init(elev=elevation, azim=azimuth)
    ax.set_box_aspect(tuple(extent), zoom=0.95)
    ax.set_axis_off()
    if mappable is not None:
        fig.colorbar(mappable, ax=ax, shrink=0.6, label="|strain| of the panel's springs")
    if title:
        ax.set_title(title)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path
