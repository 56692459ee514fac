"""Order parameters of one finished run folder (a row of the sweep table).

The columnar components of the 5-D cortical weights (x, y, q cos2phi, q sin2phi, z)
are ``z`` (index 4; the third dimension of the 2-D -> 3-D buckling problem, or
ocular dominance) and ``q`` (indices 2, 3, orientation).  Late-phase averages use
the run's snapshots (``snapshots/weights_<step>.npz``) from the last
``late_fraction`` of training plus the final weights; a preset meant for a
sweep sets ``output.snapshot_every`` small enough to give several of them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..analysis import order_parameters as op
from ..io import load_npz

COLUMNAR = {"z": 4, "q": (2, 3)}


def late_snapshots(run_dir: Path, late_fraction: float = 0.5) -> list[np.ndarray]:
    """Weights (H, W, D) of the snapshots with step >= (1 - late_fraction) n_steps, then the final ones."""
    run_dir = Path(run_dir)
    info = json.loads((run_dir / "run.json").read_text())
    n = int(info["n_steps"])
    out = []
    for p in sorted((run_dir / "snapshots").glob("weights_*.npz")):
        step = int(p.stem.split("_")[1])
        if step >= (1 - late_fraction) * n:
            out.append(load_npz(p)[0]["weights"])
    out.append(load_npz(run_dir / "weights.npz")[0]["weights"])
    return out


def sheet_sigma(cfg: dict[str, Any]) -> float:
    """The final neighbourhood width sigma_h of a preset (lattice units)."""
    s = cfg["train"]["sigma"]
    return float(s if isinstance(s, (int, float)) else s[-1])


def measure_weights(snaps: Sequence[np.ndarray], sigma_h: float, periods: Sequence[float | None],
                    torus: bool) -> dict[str, Any]:
    """Order parameters from late-phase weights ``snaps`` (the last is the final state).

    ``<name>_rms`` and ``<name>_wavelength`` are late-phase means over the
    snapshots; ``<name>_static_rms`` is the rms of the time-averaged field (the
    static pattern, with the fluctuations averaged out: the classical order parameter); ``<name>_fluct_var`` is :func:`op.fluctuation_variance`;
    ``<name>_mode_power`` the power in the shell |k| = sqrt(2)/sigma_h +- 25 %;
    ``folds`` and ``fold_fraction`` are of the final state.
    """
    k_star = math.sqrt(2) / sigma_h
    row: dict[str, Any] = {}
    final = snaps[-1]
    for name, comp in COLUMNAR.items():
        fields = [op.columnar_field(w, comp) for w in snaps]
        row[f"{name}_rms"] = float(np.mean([op.columnar_rms(c) for c in fields]))
        row[f"{name}_static_rms"] = op.columnar_rms(np.mean(fields, axis=0))
        lams = [op.peak_wavelength(c) for c in fields]
        row[f"{name}_wavelength"] = float(np.nanmedian(lams)) if np.isfinite(lams).any() else float("nan")
        row[f"{name}_fluct_var"] = op.fluctuation_variance(fields) if len(fields) > 1 else float("nan")
        row[f"{name}_mode_power"] = op.mode_power(fields, k_star)
    f = op.folds(final, periods=periods[:2], torus=torus)
    row["folds"], row["fold_fraction"] = f.count, f.fraction
    row["n_late_snapshots"] = len(snaps)
    return row


def measure_run(run_dir: Path, late_fraction: float = 0.5) -> dict[str, Any]:
    """The order parameters of a complete run folder plus its final QE/TE, arch and time."""
    from ..presets import load_preset

    run_dir = Path(run_dir)
    cfg = load_preset(run_dir / "config.toml")
    info = json.loads((run_dir / "run.json").read_text())
    f = cfg["features"]
    periods = (f["extent"][0], f["extent"][1]) if f["periodic"] else (None, None)
    row = measure_weights(late_snapshots(run_dir, late_fraction), sheet_sigma(cfg), periods,
                          cfg["sheet"]["topology"] == "torus")
    m = info.get("final_metrics") or {}
    row.update(sigma_h=sheet_sigma(cfg), quantization_error=m.get("quantization_error"),
               topographic_error=m.get("topographic_error"), arch=info.get("arch"),
               elapsed_s=info.get("elapsed_s"))
    return row
