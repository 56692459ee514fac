"""What a GCAL run folder needs beyond the SOM's: the model and stimuli a preset describes,
the measured orientation map (sine gratings over the central analysis area), the metrics
rows, the snapshots and the final map.png (the runner calls these for ``model = "gcal"``).

GCAL's map is measured with sine gratings (:mod:`cortexsim.analysis.gratings`)
over the central ``analysis_area`` square, so that the sheet's edges do not
enter the statistics.  ``gcal.response`` says which response: "afferent" (the
default), V1's afferent response before settling and without the threshold, as
Stevens, Law, Antolík & Bednar (2013) measure the maps of their model comparison
(their analysis code's measure_FF), or "settled", V1's settled activity.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .analysis.gratings import OrientationMeasurement, image_responder, measure_orientation
from .errors import CortexsimError
from .models.gcal import GCAL, training_source


def build_gcal_model(cfg: dict[str, Any]) -> GCAL:
    """The (unfitted) GCAL of a validated preset."""
    g = cfg["gcal"]
    return GCAL(area=g["area"], v1_density=g["v1_density"], lgn_density=g["lgn_density"],
                retina_density=g["retina_density"], n_iterations=cfg["train"]["n_steps"],
                contrast=g["contrast"], n_patterns=g["n_patterns"] or None, gain_control=g["gain_control"],
                homeostasis=g["homeostasis"], lgn_strength=g["lgn_strength"], aff_strength=g["aff_strength"],
                exc_strength=g["exc_strength"], inh_strength=g["inh_strength"], aff_lr=g["aff_lr"],
                inh_lr=g["inh_lr"], n_settle=g["n_settle"], theta_init=g["theta_init"],
                smoothing=g["smoothing"], homeostatic_rate=g["homeostatic_rate"],
                target_activity=g["target_activity"], random_state=cfg["experiment"]["seed"],
                arch=cfg["experiment"]["arch"])


def build_gcal_source(cfg: dict[str, Any]):
    """The training patterns of a validated preset (the model draws the same ones itself)."""
    g = cfg["gcal"]
    return training_source(g["area"], g["contrast"], g["n_patterns"] or None)


def central_slice(model: GCAL, side: float) -> slice:
    """The V1 rows (and columns) whose centres lie in the central ``side`` x ``side`` square."""
    idx = np.flatnonzero(np.abs(model.v1_centres_) <= side / 2 + 1e-9)
    return slice(int(idx[0]), int(idx[-1]) + 1)


def measure_map(model: GCAL, cfg: dict[str, Any]) -> OrientationMeasurement:
    """Orientation preference and selectivity over the central analysis area (gratings at full
    contrast), from the response ``gcal.response`` names."""
    g = cfg["gcal"]
    cut = central_slice(model, g["analysis_area"])
    response = model.afferent_response if g["response"] == "afferent" else model.respond
    respond = image_responder(response, model.retina_centres_, frequency=g["grating_frequency"])
    return measure_orientation(lambda th, ph: respond(th, ph)[cut, cut], g["n_orientations"], g["n_phases"])


def pinwheel_density_of(m: OrientationMeasurement) -> tuple[float, float, int]:
    """(rho, column spacing in V1 units, pinwheel count) of a measured map on an open (non-periodic) sheet."""
    from .analysis.pinwheels import find_pinwheels
    from .analysis.spacing import column_spacing

    field = m.field
    lam = column_spacing(field, periodic=False)
    n = len(find_pinwheels(field, periodic=False))
    H, W = field.shape
    return float(n * lam ** 2 / ((H - 1) * (W - 1))), float(lam), n


def metrics_row(model: GCAL, cfg: dict[str, Any]) -> dict[str, Any]:
    """One metrics.csv row (without step and elapsed time): activity, threshold, selectivity, rho."""
    m = measure_map(model, cfg)
    try:
        rho = round(pinwheel_density_of(m)[0], 4)
    except CortexsimError:  # no map yet (e.g. no response at all): nothing to count
        rho = None
    return {"mean_activity": round(float(model.average_activity_.mean()), 6),
            "mean_threshold": round(float(model.threshold_.mean()), 6),
            "selectivity": round(float(m.selectivity.mean()), 6), "rho": rho}


def snapshot_arrays(model: GCAL, cfg: dict[str, Any]) -> dict[str, np.ndarray]:
    """A snapshot's arrays: the measured map (for the stability index) and the thresholds;
    the fields themselves are in the checkpoint, and would make every snapshot as large."""
    m = measure_map(model, cfg)
    return {"preference": m.preference.astype(np.float32), "selectivity": m.selectivity.astype(np.float32),
            "threshold": model.threshold_}


def write_gcal_outputs(run_dir: Path, model: GCAL, cfg: dict[str, Any], meta: dict[str, Any]) -> dict[str, Any]:
    """weights.npz (afferent fields), orientation_map.npz and map.png of a finished run; returns the map's numbers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .analysis.pinwheels import find_pinwheels
    from .io import atomic_save_npz, atomic_savefig
    from .viz import plot_orientation_ocularity

    atomic_save_npz(run_dir / "weights.npz", meta={**meta, "step": model.t_}, weights=model.weights_,
                    threshold=model.threshold_)
    m = measure_map(model, cfg)
    title = (f"{cfg['experiment']['name']}: GCAL V1 {model.geometry_.n_v1}x{model.geometry_.n_v1} "
             f"(central {m.preference.shape[0]}x{m.preference.shape[1]}), seed {meta['seed']}, {meta['arch']}")
    summary: dict[str, Any] = {"selectivity": float(m.selectivity.mean())}
    try:
        rho, lam, n = pinwheel_density_of(m)
        pinwheels = find_pinwheels(m.field, periodic=False)
        summary.update(rho=rho, column_spacing_units=lam, n_pinwheels=n)
        title += f"\nrho = {rho:.2f} ({n} pinwheels, spacing {lam:.1f} units), {model.t_} iterations"
    except CortexsimError as exc:
        pinwheels, title = None, f"{title}\n(pinwheels not drawn: {exc})"
    atomic_save_npz(run_dir / "orientation_map.npz", meta={**meta, "step": model.t_, **summary},
                    preference=m.preference, selectivity=m.selectivity, tuning=m.tuning)
    fig, ax = plt.subplots(figsize=(6, 6))
    plot_orientation_ocularity(m.preference, q=m.selectivity / max(float(m.selectivity.max()), 1e-12), ax=ax,
                               pinwheels=pinwheels, title=title)
    atomic_savefig(fig, run_dir / "map.png", dpi=120, bbox_inches="tight",
                   metadata={"Description": f"cortexsim {meta['versions']['cortexsim']} seed={meta['seed']} "
                                            f"arch={meta['arch']}"})
    plt.close(fig)
    return summary


def stability_indices(run_dir: str | Path) -> list[tuple[int, float]]:
    """(iteration, SI) of every snapshot's measured map against the run's final map
    (orientation_map.npz), Stevens et al. (2013)'s stability index."""
    from .analysis.gratings import stability_index
    from .io import load_npz

    run_dir = Path(run_dir)
    final, _ = load_npz(run_dir / "orientation_map.npz")
    out = []
    for f in sorted((run_dir / "snapshots").glob("weights_*.npz")):
        arrays, meta = load_npz(f)
        out.append((int(meta["step"]), stability_index(arrays["preference"], final["preference"])))
    return out
