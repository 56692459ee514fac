"""Drawings of a trained SOM: U-matrix, hit map and component planes, on either lattice.

Each unit is drawn as its lattice cell: a unit square on the rectangular
lattice, a regular hexagon (pointy top, touching its six neighbours) on the
hexagonal one, at the positions of :func:`cortexsim.models.lattice.unit_positions`;
row 0 is at the top, as in ``weights_[row, col]``.  The values come in as
arrays (what :meth:`cortexsim.SOM.distance_map`, ``activation_response`` and
``weights_`` measured).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from cortexsim.models.lattice import unit_positions

HEX_RADIUS = 1.0 / np.sqrt(3.0)  # circumradius of a hexagon of width 1 (neighbours 1 apart)


def _axes(ax, size=(5.0, 4.5)):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=size)
    return ax


def cell_polygons(shape: tuple[int, int], lattice: str) -> np.ndarray:
    """(N, k, 2) vertices of each unit's cell (k = 6 hexagonal, 4 rectangular)."""
    pos = unit_positions(shape, lattice)
    if lattice == "hexagonal":
        ang = np.deg2rad(90 + 60 * np.arange(6))
        corner = HEX_RADIUS * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    else:
        corner = 0.5 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    return pos[:, None, :] + corner[None]


def plot_lattice_values(values: np.ndarray, lattice: str = "rectangular", ax=None, cmap: str = "viridis",
                        vmin: float | None = None, vmax: float | None = None, colorbar: bool = True,
                        label: str | None = None, edgecolor: str = "none"):
    """Colour each unit's cell by ``values`` (H, W); returns the PolyCollection."""
    from matplotlib.collections import PolyCollection

    ax = _axes(ax)
    v = np.asarray(values, float)
    shape = v.shape
    coll = PolyCollection(cell_polygons(shape, lattice), array=v.ravel(), cmap=cmap, edgecolors=edgecolor,
                          linewidths=0.3)
    coll.set_clim(vmin if vmin is not None else np.nanmin(v), vmax if vmax is not None else np.nanmax(v))
    ax.add_collection(coll)
    verts = cell_polygons(shape, lattice).reshape(-1, 2)
    ax.set_xlim(verts[:, 0].min() - 0.1, verts[:, 0].max() + 0.1)
    ax.set_ylim(verts[:, 1].max() + 0.1, verts[:, 1].min() - 0.1)  # row 0 at the top
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if colorbar:
        ax.figure.colorbar(coll, ax=ax, fraction=0.046, pad=0.03, label=label)
    return coll


def plot_u_matrix(u_matrix: np.ndarray, lattice: str = "rectangular", ax=None,
                  winners: np.ndarray | None = None, labels: Sequence | None = None,
                  markers: str = "os^vDP*Xph<>", jitter: float = 0.25, seed: int = 0, title: str | None = None):
    """The U-matrix (dark: close prototypes; light: a cluster border) and, if ``winners``
    (row-major unit index per sample) and ``labels`` are given, one marker per class
    at each sample's winner (jittered inside the cell so that overlaps show)."""
    import matplotlib.pyplot as plt

    ax = _axes(ax)
    plot_lattice_values(u_matrix, lattice, ax, cmap="bone_r", vmin=0.0, label="distance to neighbours")
    if winners is not None and labels is not None:
        pos = unit_positions(np.shape(u_matrix), lattice)[np.asarray(winners)]
        pos = pos + np.random.default_rng(seed).uniform(-jitter, jitter, pos.shape)
        lab = np.asarray(labels)
        colours = plt.get_cmap("tab10")
        for k, c in enumerate(np.unique(lab)):
            sel = lab == c
            ax.scatter(pos[sel, 0], pos[sel, 1], s=14, marker=markers[k % len(markers)], facecolors="none",
                       edgecolors=[colours(k % 10)], linewidths=0.9, label=str(c))
        ax.legend(loc="upper left", bbox_to_anchor=(1.25, 1.0), fontsize=7, title="class", frameon=False)
    if title:
        ax.set_title(title)
    return ax


def plot_hit_map(counts: np.ndarray, lattice: str = "rectangular", ax=None, annotate: bool | None = None,
                 title: str | None = None):
    """Samples won per unit (``activation_response``); counts written in the cells of small maps."""
    ax = _axes(ax)
    c = np.asarray(counts)
    plot_lattice_values(c, lattice, ax, cmap="Blues", vmin=0, label="hits", edgecolor="0.8")
    if annotate is None:
        annotate = c.size <= 400
    if annotate:
        pos = unit_positions(c.shape, lattice)
        top = max(int(c.max()), 1)
        for (x, y), n in zip(pos, c.ravel()):
            if n:
                ax.text(x, y, str(int(n)), ha="center", va="center", fontsize=5,
                        color="white" if n > 0.6 * top else "black")
    if title:
        ax.set_title(title)
    return ax


def plot_component_planes(weights: np.ndarray, lattice: str = "rectangular", names: Sequence[str] | None = None,
                          n_cols: int = 4, fig=None, cmap: str = "coolwarm"):
    """One panel per input dimension k: the prototypes' component w_jk over the sheet."""
    import matplotlib.pyplot as plt

    w = np.asarray(weights)
    d = w.shape[-1]
    n_cols = min(n_cols, d)
    n_rows = -(-d // n_cols)
    if fig is None:
        fig = plt.figure(figsize=(3.0 * n_cols, 2.6 * n_rows))
    for k in range(d):
        ax = fig.add_subplot(n_rows, n_cols, k + 1)
        plot_lattice_values(w[..., k], lattice, ax, cmap=cmap)
        ax.set_title(names[k] if names is not None else f"component {k}", fontsize=9)
    return fig
