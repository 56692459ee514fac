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

    spectrum_panel(axes[1], stats)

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


def spectrum_panel(ax, stats: dict) -> None:
    """The orientation field's radial power spectrum with 2 pi / Lambda marked."""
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


def plot_gcal_statistics(stats: dict, stability: list[tuple[int, float]], selectivity: np.ndarray,
                         note: str | None = None, fig=None, title: str | None = None):
    """Three panels for a map without ocular dominance (GCAL).

    (a) Stevens et al. (2013)'s stability index of each snapshot against the final map,
    SI = 1 - (4 / (n pi)) sum |(F - O) mod pi/2|, with SI = 0.9 dashed; (b) the radial
    power spectrum as in :func:`plot_statistics`; (c) the histogram of the selectivity
    (vector average of the grating responses), its mean marked.  ``note`` is printed
    under the panels (why the OD panels are missing).  Returns the figure.
    """
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(11, 3.6))
    axes = fig.subplots(1, 3)
    ax = axes[0]
    if stability:
        it, si = np.asarray(stability, dtype=float).T
        ax.plot(it, si, "o-", color="k", ms=3, lw=1)
        ax.axhline(0.9, ls="--", color="tab:red", lw=0.8, label="SI = 0.9")
        ax.set_ylim(min(0.0, float(si.min()) - 0.05), 1.05)
        ax.legend(fontsize=7, loc="lower right")
    ax.set_xlabel("iteration", fontsize=8)
    ax.set_ylabel("stability index vs final map", fontsize=8)
    ax.set_title("stability (Stevens et al. 2013)", fontsize=9)
    spectrum_panel(axes[1], stats)
    ax = axes[2]
    q = np.asarray(selectivity, dtype=float).ravel()
    ax.hist(q, bins=np.linspace(0, 1, 26), color="0.6", edgecolor="k", density=True)
    ax.axvline(q.mean(), color="tab:red", lw=1, label=f"mean {q.mean():.3f}")
    ax.legend(fontsize=7)
    ax.set_xlabel("orientation selectivity |V| / \u03a3R", fontsize=8)
    ax.set_ylabel("density", fontsize=8)
    ax.set_title("selectivity (sine gratings)", fontsize=9)
    for a in axes:
        a.tick_params(labelsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.06 if note else 0, 1, 1))
    if note:
        fig.text(0.5, 0.015, note, ha="center", va="bottom", fontsize=8, style="italic")
    return fig
