"""Colour coding of orientation maps (the colour circle of Blasdel 1992)."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import hsv_to_rgb

from cortexsim.errors import ConfigError


def split_orientation(phi_or_field: np.ndarray, q: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Return (phi in [0, pi), q or None) from angles + q, or from a complex field."""
    arr = np.asarray(phi_or_field)
    if np.iscomplexobj(arr):
        return np.mod(np.angle(arr) / 2.0, np.pi), (np.abs(arr) if q is None else np.asarray(q, dtype=float))
    return np.mod(arr.astype(float), np.pi), (None if q is None else np.asarray(q, dtype=float))


def orientation_rgb(phi: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
    """H x W x 3 RGB image of an orientation map.

    Hue = ``phi / pi`` so the 180 degrees of orientation go once around the
    colour circle (Blasdel 1992); brightness = ``q / q_ref`` clipped to
    [0, 1], with ``q_ref`` the 99th percentile of ``q`` (so one outlier does
    not darken the map); full brightness when ``q`` is None.  ``phi`` may
    also be the complex field ``q*exp(2i*phi)``.
    """
    phi, q = split_orientation(phi, q)
    if phi.ndim != 2:
        raise ConfigError("phi", f"must be a 2-D map, got shape {phi.shape}")
    if not np.all(np.isfinite(phi)):
        raise ConfigError("phi", "contains NaN/inf values")
    value = np.ones_like(phi)
    if q is not None:
        if q.shape != phi.shape:
            raise ConfigError("q", f"shape {q.shape} differs from phi's {phi.shape}")
        q_ref = np.nanpercentile(np.abs(q), 99)
        value = np.clip(np.abs(q) / q_ref, 0, 1) if q_ref > 0 else np.zeros_like(phi)
    hsv = np.stack([phi / np.pi, np.ones_like(phi), value], axis=-1)
    return hsv_to_rgb(np.clip(hsv, 0, 1))


def colour_circle(ax, size: int = 101) -> None:
    """Draw the orientation colour-circle legend (a ring of hues) on ``ax``."""
    yy, xx = np.mgrid[-1:1:size * 1j, -1:1:size * 1j]
    # orientation of a bar through the centre: angle of the position vector mod pi,
    # y up so that 0 deg is horizontal and 90 deg vertical on screen
    phi = np.mod(np.arctan2(-yy, xx), np.pi)
    r = np.hypot(xx, yy)
    rgba = np.concatenate([orientation_rgb(phi), ((r > 0.55) & (r <= 1.0))[..., None].astype(float)], axis=-1)
    ax.imshow(rgba, extent=(-1, 1, -1, 1))
    for deg in (0, 45, 90, 135):
        t = np.deg2rad(deg)
        ax.plot([0.25 * np.cos(t), -0.25 * np.cos(t)], [0.25 * np.sin(t), -0.25 * np.sin(t)], lw=0.8, color="k")
        ax.text(1.2 * np.cos(t), 1.2 * np.sin(t), f"{deg}\N{DEGREE SIGN}", ha="center", va="center", fontsize=6)
    ax.set_xlim(-1.45, 1.45)
    ax.set_ylim(-1.45, 1.45)
    ax.set_axis_off()
