"""Drawing primitives shared by the experiments' figure functions and the book's plots
(:mod:`replica.book.plotting`)."""

from __future__ import annotations

import numpy as np


def lattice_cells(ax, som, facecolors, edgecolor="0.6", lw=0.3):
    """Draw every unit as a cell of the lattice (pointy-top hexagons, or squares), row 0 on top;
    returns the drawn unit positions."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import RegularPolygon

    pos = som.positions() * [1, -1]
    if som.topology == "hexa":
        cells = [RegularPolygon(p, 6, radius=1 / np.sqrt(3), orientation=0) for p in pos]
    else:
        cells = [RegularPolygon(p, 4, radius=np.sqrt(0.5), orientation=np.pi / 4) for p in pos]
    ax.add_collection(PatchCollection(cells, facecolors=facecolors, edgecolors=edgecolor,
                                      linewidths=lw))
    ax.set_xlim(pos[:, 0].min() - 0.7, pos[:, 0].max() + 0.7)
    ax.set_ylim(pos[:, 1].min() - 0.7, pos[:, 1].max() + 0.7)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    return pos
