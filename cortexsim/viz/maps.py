"""Map drawings: orientation + ocularity (``map.png``) and Fig. 4 of Schulten & Zeller.

These functions draw what analysis measured: the pinwheels and the
iso-orientation lines come in as arguments
(:func:`cortexsim.analysis.overlays.map_overlays` measures both).
"""

from __future__ import annotations

import numpy as np

from cortexsim.viz.colour import colour_circle, orientation_rgb, split_orientation


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(5, 5))
    return ax


def _draw_pinwheels(ax, pinwheels: np.ndarray, size: float = 18) -> None:
    """Mark pinwheels (rows y, x, charge): +1/2 white circles, -1/2 black circles (both edged)."""
    pw = np.asarray(pinwheels, dtype=float).reshape(-1, 3)
    pos, neg = pw[pw[:, 2] > 0], pw[pw[:, 2] < 0]
    ax.scatter(pos[:, 1], pos[:, 0], s=size, c="white", edgecolors="black", linewidths=0.7, label="+1/2", zorder=5)
    ax.scatter(neg[:, 1], neg[:, 0], s=size, c="black", edgecolors="white", linewidths=0.7, label="\N{MINUS SIGN}1/2", zorder=5)


def _draw_od_borders(ax, od: np.ndarray, lw: float = 1.2) -> None:
    """OD borders = zero contour of the (mean-free) ocular dominance z."""
    z = np.asarray(od, dtype=float)
    ax.contour(z - z.mean(), levels=[0.0], colors="black", linewidths=lw)


def plot_orientation_ocularity(phi, q=None, od=None, ax=None, pinwheels: np.ndarray | None = None,
                               title: str | None = None):
    """Orientation map on the colour circle, OD borders in black, pinwheels by sign.

    ``phi``: angles in radians (H, W) or the complex field ``q*exp(2i*phi)``;
    ``q``: selectivity (brightness); ``od``: ocular dominance ``z`` whose zero
    contour (after removing its mean) is drawn; ``pinwheels``: rows (y, x,
    charge) as :func:`cortexsim.analysis.find_pinwheels` measures them, +1/2
    white and -1/2 black dots (None: none drawn).  Returns the matplotlib axes.
    """
    phi, q = split_orientation(phi, q)
    ax = _axes(ax)
    ax.imshow(orientation_rgb(phi, q), interpolation="nearest")
    if od is not None:
        _draw_od_borders(ax, od)
    if pinwheels is not None:
        _draw_pinwheels(ax, pinwheels)
    H, W = phi.shape
    ax.set_xlim(-0.5, W - 0.5)
    ax.set_ylim(H - 0.5, -0.5)
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def plot_iso_orientation(iso_lines, shape: tuple[int, int], od=None, ax=None, pinwheels: np.ndarray | None = None,
                         title: str | None = None):
    """Fig. 4 right: iso-orientation lines, the 0 deg line medium grey, the others light grey.

    ``iso_lines``: (theta, [polylines (n, 2) row, col]) as
    :func:`cortexsim.analysis.iso_orientation_contours` measures them;
    ``shape``: the map's (H, W).  OD borders black, pinwheels by sign.
    """
    ax = _axes(ax)
    ax.set_facecolor("white")
    for theta, lines in iso_lines:
        zero = np.isclose(theta, 0.0)
        for line in lines:
            ax.plot(line[:, 1], line[:, 0], color=("0.45" if zero else "0.78"),
                    lw=(1.3 if zero else 0.6), zorder=(3 if zero else 2))
    if od is not None:
        _draw_od_borders(ax, od, lw=1.4)
    if pinwheels is not None:
        _draw_pinwheels(ax, pinwheels, size=14)
    H, W = shape
    ax.set_xlim(-0.5, W - 0.5)
    ax.set_ylim(H - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def plot_fig4(phi, overlays, q=None, od=None, title: str | None = None, fig=None):
    """Fig. 4 of Schulten & Zeller (after Blasdel 1992; Obermayer & Blasdel 1993).

    Left: orientation on the colour circle (brightness = selectivity q),
    OD borders black, pinwheels marked by sign, with a colour-circle legend.
    Right: iso-orientation lines (light grey; the 0 deg line medium grey), OD
    borders black, pinwheels by sign.  ``overlays``: the
    :class:`~cortexsim.analysis.overlays.MapOverlays` of the same map.
    Returns the figure.
    """
    import matplotlib.pyplot as plt

    phi, q = split_orientation(phi, q)
    if fig is None:
        H, W = phi.shape
        fig = plt.figure(figsize=(10, 5.2 * H / W + 0.6))
    left = fig.add_axes((0.02, 0.04, 0.46, 0.86))
    right = fig.add_axes((0.52, 0.04, 0.46, 0.86))
    plot_orientation_ocularity(phi, q, od, ax=left, pinwheels=overlays.pinwheels, title="orientation preference")
    plot_iso_orientation(overlays.iso_lines, phi.shape, od, ax=right, pinwheels=overlays.pinwheels,
                         title=f"iso-orientation lines every {overlays.step_deg:g}\N{DEGREE SIGN}"
                               + (", OD borders" if od is not None else ""))
    legend = fig.add_axes((0.0, 0.80, 0.11, 0.18))
    colour_circle(legend)
    handles, labels = left.get_legend_handles_labels()
    if handles:
        right.legend(handles, labels, loc="upper right", fontsize=7, framealpha=0.8, title="pinwheels",
                     title_fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig
