"""Plots of map statistics: crossing angles, power spectrum, pinwheel-OD distances."""

from __future__ import annotations

import numpy as np


def plot_statistics(stats: dict, fig=None, title: str | None = None):
    """Three panels from an :func:`cortexsim.analysis.analyse_map` dict.

    (a) histogram of iso-orientation / OD-border crossing angles (dashed:
    chance, uniform); (b) radial power spectrum of the orientation field with
    ``2 pi / Lambda`` marked; (c) histogram of pinwheel distances to the
    nearest OD border in units of ``Lambda_OD / 4`` (dashed: all pixels'
    mean).  Panels whose statistic is undefined say why.  Returns the figure.
    """
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(11, 3.4))
    axes = fig.subplots(1, 3)

    ax = axes[0]
    ca = stats.get("crossing_angles") or {}
    if ca.get("fraction"):
        edges = np.asarray(ca["bins_deg"])
        ax.bar(edges[:-1], ca["fraction"], width=np.diff(edges), align="edge", color="0.6", edgecolor="k")
        ax.axhline(1.0 / (len(edges) - 1), ls="--", color="k", lw=0.8, label="chance")
        ax.set_title(f"crossing angle (mean {ca['mean_deg']:.1f}\N{DEGREE SIGN})", fontsize=9)
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, ca.get("reason", "undefined"), ha="center", va="center", fontsize=8, wrap=True)
    ax.set_xlabel("angle between iso-orientation line and OD border (deg)", fontsize=8)
    ax.set_ylabel("fraction of border points", fontsize=8)

    ax = axes[1]
    sp = stats.get("spectrum") or {}
    if sp.get("power"):
        k = np.asarray(sp["k_rad_per_px"])
        ax.plot(k, sp["power"], color="k", lw=1)
        lam = (stats.get("orientation_spacing") or {}).get("spectral_px")
        if lam:
            ax.axvline(2 * np.pi / lam, color="tab:red", ls="--", lw=0.8, label=f"2\u03c0/\u039b, \u039b={lam:.1f} px")
            ax.legend(fontsize=7)
        ax.set_xlim(0, min(k.max(), np.pi))
    ax.set_xlabel("wavenumber |k| (rad/px)", fontsize=8)
    ax.set_ylabel("ring-integrated power (normalised)", fontsize=8)
    ax.set_title("power spectrum of q e^{2i\u03c6}", fontsize=9)

    ax = axes[2]
    pos = stats.get("pinwheel_od_position") or {}
    d = pos.get("normalised_distance")
    if d:
        ax.hist(d, bins=np.linspace(0, max(2.0, max(d)), 11), color="0.6", edgecolor="k", density=True)
        ax.axvline(pos["mean_all_pixels"], color="k", ls="--", lw=0.8, label="all pixels (mean)")
        ax.axvline(pos["mean"], color="tab:red", lw=1, label="pinwheels (mean)")
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, pos.get("reason", "undefined"), ha="center", va="center", fontsize=8)
    ax.set_xlabel("pinwheel distance to OD border / (\u039b_OD/4)", fontsize=8)
    ax.set_ylabel("density", fontsize=8)
    ax.set_title("pinwheels relative to OD pattern", fontsize=9)
    for a in axes:
        a.tick_params(labelsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
