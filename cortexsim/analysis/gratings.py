"""Orientation maps measured as experimentalists measure them: responses to sine gratings.

For each of K orientations theta_k (evenly spaced over [0, pi)) and P phases,
a full-field sine grating is shown and every unit's response recorded; a
unit's tuning value R_k is its largest response over the phases.  The
preference and selectivity are the vector average of the tuning curve
(Swindale 1998; Topographica's measure_sine_pref, used by Stevens, Law,
Antolík & Bednar 2013):

    V = sum_k R_k exp(2 i theta_k),   preference = arg(V) / 2 in [0, pi),
    selectivity = |V| / sum_k R_k     in [0, 1]  (0 for a unit that never responds).

The measurement only needs a callable giving the sheet's response to a
grating of a given orientation and phase, so the same protocol applies to any
model: :func:`image_responder` wraps a model that sees retina images (GCAL),
:func:`feature_responder` a sheet of prototypes in a feature space (the SOM,
the elastic net), whose unit j responds with sum_s I_s exp(-|v_s - w_j|^2 / 2 s^2)
to the grating's local stimuli v_s, weighted by the grating's intensity I_s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..errors import ConfigError

#: respond(orientation, phase) -> the sheet's responses (any shape, the same every call)
Responder = Callable[[float, float], np.ndarray]


@dataclass(frozen=True)
class OrientationMeasurement:
    """``preference`` in [0, pi) and ``selectivity`` in [0, 1], shaped as the responses;
    ``tuning`` (K, ...) the peak response over phase per orientation; ``orientations``, ``phases``."""

    preference: np.ndarray
    selectivity: np.ndarray
    tuning: np.ndarray
    orientations: np.ndarray
    phases: np.ndarray

    @property
    def field(self) -> np.ndarray:
        """selectivity * exp(2 i preference): the complex orientation field the pinwheel analysis takes."""
        return self.selectivity * np.exp(2j * self.preference)


def sine_grating(centres: np.ndarray, orientation: float, phase: float, frequency: float,
                 contrast: float = 1.0) -> np.ndarray:
    """(R, R) grating c (1 + sin(2 pi f (-x sin theta + y cos theta) + phase)) / 2 on a square
    retina whose unit centres are ``centres`` (rows y, columns x): bars run along ``orientation``
    (radians from the x axis), as the training Gaussians' long axes do."""
    y, x = centres[:, None], centres[None, :]
    across = -x * np.sin(orientation) + y * np.cos(orientation)
    return (0.5 * contrast * (1.0 + np.sin(2 * np.pi * frequency * across + phase))).astype(np.float32)


def measure_orientation(respond: Responder, n_orientations: int = 8, n_phases: int = 4) -> OrientationMeasurement:
    """Preference and selectivity by the vector average of the module docstring."""
    if not isinstance(n_orientations, int) or n_orientations < 8:
        raise ConfigError("n_orientations", f"must be an integer >= 8, got {n_orientations!r}")
    if not isinstance(n_phases, int) or n_phases < 4:
        raise ConfigError("n_phases", f"must be an integer >= 4, got {n_phases!r}")
    thetas = np.arange(n_orientations) * np.pi / n_orientations
    phases = np.arange(n_phases) * 2 * np.pi / n_phases
    tuning = np.stack([np.max(np.stack([np.asarray(respond(float(th), float(ph)), np.float64)
                                        for ph in phases]), axis=0) for th in thetas])
    if not np.isfinite(tuning).all():
        raise ConfigError("respond", "returned NaN or infinite responses")
    tuning = np.maximum(tuning, 0.0)  # a vector average of rates: negative responses are no response
    vec = np.tensordot(np.exp(2j * thetas), tuning, axes=(0, 0))
    total = tuning.sum(axis=0)
    selectivity = np.where(total > 0, np.abs(vec) / np.where(total > 0, total, 1.0), 0.0)
    preference = (np.angle(vec) % (2 * np.pi)) / 2
    return OrientationMeasurement(preference, selectivity, tuning, thetas, phases)


def image_responder(respond_images: Callable[[np.ndarray], np.ndarray], centres: np.ndarray,
                    frequency: float = 2.4, contrast: float = 1.0) -> Responder:
    """A :data:`Responder` for a model that maps retina images (n, R, R) to responses (n, ...):
    e.g. ``image_responder(gcal.respond, gcal.retina_centres_)``.  Topographica measures GCAL at
    2.4 cycles per sheet unit."""
    def respond(orientation: float, phase: float) -> np.ndarray:
        return respond_images(sine_grating(centres, orientation, phase, frequency, contrast)[None])[0]
    return respond


def feature_responder(weights: np.ndarray, extent: Sequence[float], q: float, width: float,
                      frequency: float, n_samples: int = 32, z: float = 0.0,
                      periodic: bool = True) -> Responder:
    """A :data:`Responder` for a sheet of prototypes w_j = (x, y, q cos 2phi, q sin 2phi, z) (H, W, 5),
    the cortical feature space of Obermayer, Blasdel & Schulten (1992).  A grating of orientation theta
    and phase is the set of stimuli v_s = (x_s, y_s, q cos 2theta, q sin 2theta, z) on an
    ``n_samples`` x ``n_samples`` grid over the retina's ``extent`` (Lx, Ly), weighted by the
    grating's intensity there (``frequency`` in cycles per retina unit); distances in x, y take
    the short way round when ``periodic``."""
    w = np.asarray(weights, np.float64)
    if w.ndim != 3 or w.shape[2] != 5:
        raise ConfigError("weights", f"must be (H, W, 5) cortical prototypes, got shape {w.shape}")
    lx, ly = float(extent[0]), float(extent[1])
    gx = (np.arange(n_samples) + 0.5) * lx / n_samples
    gy = (np.arange(n_samples) + 0.5) * ly / n_samples
    sx, sy = np.meshgrid(gx, gy)
    sx, sy = sx.ravel(), sy.ravel()
    flat = w.reshape(-1, 5)

    def dist2_xy(a: np.ndarray, b: np.ndarray, period: float) -> np.ndarray:
        d = np.abs(a[:, None] - b[None, :])
        return np.minimum(d, period - d) ** 2 if periodic else d ** 2

    d_xy = dist2_xy(flat[:, 0], sx, lx) + dist2_xy(flat[:, 1], sy, ly)  # (N, S), the same every grating

    def respond(orientation: float, phase: float) -> np.ndarray:
        across = -sx * np.sin(orientation) + sy * np.cos(orientation)
        intensity = 0.5 * (1 + np.sin(2 * np.pi * frequency * across + phase))
        d_f = ((flat[:, 2] - q * np.cos(2 * orientation)) ** 2 + (flat[:, 3] - q * np.sin(2 * orientation)) ** 2
               + (flat[:, 4] - z) ** 2)
        r = np.exp(-(d_xy + d_f[:, None]) / (2 * width ** 2)) @ intensity
        return r.reshape(w.shape[:2])
    return respond


def stability_index(preference: np.ndarray, final: np.ndarray) -> float:
    """Stevens, Law, Antolík & Bednar (2013)'s stability index of a map against the final map,

        SI = 1 - (4 / (n pi)) sum_i d_i ,   d_i = |F_i - O_i| folded into [0, pi/2]

    (the orientation difference the short way round, period pi): 1 for the same map, ~0 for
    unrelated maps (the mean of d is then pi/4), -1 for everywhere orthogonal preferences."""
    a = np.asarray(preference, np.float64)
    b = np.asarray(final, np.float64)
    if a.shape != b.shape or a.size == 0:
        raise ConfigError("preference", f"must match the final map's shape {b.shape}, got {a.shape}")
    d = np.abs(a - b) % np.pi
    d = np.minimum(d, np.pi - d)
    return float(1.0 - 4.0 / (np.pi * d.size) * d.sum())
