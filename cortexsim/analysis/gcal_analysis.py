"""The measures of a GCAL run folder: pinwheels, column spacing, density, selectivity, stability.

A GCAL run (``cortexsim run scenes/gcal.toml``) does not keep its map in its weights:
the run measures it with sine gratings (:mod:`cortexsim.analysis.gratings`) over the
central analysis area and stores it in ``orientation_map.npz`` (the final map) and in
``snapshots/weights_<iteration>.npz`` (preference and selectivity every
``snapshot_every`` iterations).  This module reads those maps and measures them as the
SOM's maps are measured (:func:`cortexsim.analysis.analyse_map`, on an open sheet):

    rho = n_pinwheels * Lambda^2 / A,  A = (H - 1)(W - 1)   (Kaschube et al. 2010)

with Lambda the power spectrum's mean wavelength on its ring (:mod:`.spacing`); beside it
``rho_peak_fit`` with Lambda measured as Stevens et al. (2013) measure it, the fitted peak of
the ring-mean spectrum (:mod:`.peak_fit_spacing`), whose densities near pi are GCAL's
published result; and the stability index of Stevens, Law, Antolík & Bednar (2013) of each snapshot against the
final map,

    SI = 1 - (4 / (n pi)) sum_i |(F_i - O_i) mod pi/2|     (:func:`.gratings.stability_index`).

GCAL has one eye, so the ocular-dominance measures are left undefined, with the reason
given (``analyse_map(..., od=None)``).  Only reads files: :func:`analyse_gcal_run` writes
nothing.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cortexsim.analysis.gratings import stability_index
from cortexsim.analysis.peak_fit_spacing import peak_fit_spacing
from cortexsim.analysis.stats import analyse_map
from cortexsim.errors import ConfigError, CortexsimError

#: Stevens et al. (2013) call a map stable once its SI against the final map stays above this
STABLE_SI = 0.9

#: why the ocular-dominance parts of a report are empty for GCAL
NO_OD_NOTE = "GCAL has one eye (no ocular dominance): OD borders, OD spacing, crossing angles " \
             "and pinwheel-OD distances are skipped"


@dataclass(frozen=True)
class GcalMap:
    """One measured map of a run: ``preference`` in [0, pi), ``selectivity`` in [0, 1], at ``iteration``."""

    iteration: int
    preference: np.ndarray
    selectivity: np.ndarray

    @property
    def field(self) -> np.ndarray:
        """selectivity * exp(2i preference), the complex field the pinwheel analysis takes."""
        return self.selectivity * np.exp(2j * self.preference)


def _read_json(path: Path) -> dict[str, Any]:
    try:
        info = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), f"cannot be read as JSON ({exc})") from None
    if not isinstance(info, dict):
        raise ConfigError(str(path), "is not a run's record (not a JSON object)")
    return info


def run_config(run_dir: str | Path) -> dict[str, Any]:
    """The config a run folder was made with (its config.toml), or {} if it has none."""
    toml = Path(run_dir) / "config.toml"
    if not toml.is_file():
        return {}
    try:
        return tomllib.loads(toml.read_text())
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(toml), f"cannot be read ({exc})") from None


def is_gcal_run(run_dir: str | Path) -> bool:
    """Whether ``run_dir`` is a run folder of ``experiment.model = "gcal"``."""
    path = Path(run_dir)
    if not (path / "run.json").is_file():
        return False
    return run_config(path).get("experiment", {}).get("model") == "gcal"


def _load_map(path: Path, iteration: int | None = None) -> GcalMap:
    from cortexsim.io import load_npz

    try:
        arrays, meta = load_npz(path)
    except (OSError, ValueError, KeyError) as exc:
        raise ConfigError(str(path), f"cannot be read ({exc})") from None
    missing = [k for k in ("preference", "selectivity") if k not in arrays]
    if missing:
        raise ConfigError(str(path), f"has no {', '.join(missing)}: not a GCAL map measured with gratings")
    pref, sel = (np.asarray(arrays[k], np.float64) for k in ("preference", "selectivity"))
    if pref.ndim != 2 or pref.shape != sel.shape or not (np.isfinite(pref).all() and np.isfinite(sel).all()):
        raise ConfigError(str(path), f"preference and selectivity must be finite maps of one (H, W) shape, "
                                     f"got {pref.shape} and {sel.shape}")
    step = meta.get("step", iteration)
    if not isinstance(step, int):
        raise ConfigError(str(path), "records no iteration ('step' in its meta)")
    return GcalMap(int(step), pref, sel)


def load_gcal_maps(run_dir: str | Path) -> tuple[list[GcalMap], GcalMap]:
    """(snapshot maps by iteration, final map) of a finished GCAL run folder."""
    path = Path(run_dir)
    final_file = path / "orientation_map.npz"
    if not final_file.is_file():
        info = _read_json(path / "run.json") if (path / "run.json").is_file() else {}
        raise ConfigError(str(path), f"GCAL run is unfinished (status {info.get('status', 'unknown')}, step "
                                     f"{info.get('step', '?')} of {info.get('n_steps', '?')}; no "
                                     f"orientation_map.npz yet); finish it with: cortexsim resume {path}")
    final = _load_map(final_file)
    snaps = sorted((_load_map(f) for f in (path / "snapshots").glob("weights_*.npz")), key=lambda m: m.iteration)
    for m in snaps:
        if m.preference.shape != final.preference.shape:
            raise ConfigError(str(path / "snapshots"), f"snapshot of iteration {m.iteration} is "
                                                       f"{m.preference.shape}, the final map {final.preference.shape}")
    return [m for m in snaps if m.iteration < final.iteration], final


def stability_curve(snapshots: list[GcalMap], final: GcalMap) -> list[tuple[int, float]]:
    """(iteration, SI against the final map) for every snapshot, then the final map itself (SI = 1)."""
    return [(m.iteration, stability_index(m.preference, final.preference)) for m in [*snapshots, final]]


def stable_from(curve: list[tuple[int, float]], level: float = STABLE_SI) -> int | None:
    """The first iteration from which SI stays above ``level`` to the end (None: never)."""
    first = None
    for it, si in curve:
        if si > level:
            first = it if first is None else first
        else:
            first = None
    return first


def gcal_provenance(run_dir: Path, info: dict[str, Any], config: dict[str, Any]) -> dict[str, Any]:
    """Where a GCAL report came from (the same keys as the SOM's ``cortexsim analyse``)."""
    from cortexsim.io import versions

    exp = config.get("experiment", {})
    return {"run_dir": str(run_dir.resolve()), "name": info.get("name", exp.get("name")), "model": "gcal",
            "seed": info.get("seed", exp.get("seed")), "arch": info.get("arch", exp.get("arch")),
            "step": info.get("step"), "status": info.get("status"), "run_versions": info.get("versions"),
            "analysis_versions": versions(), "config": config}


def analyse_gcal_run(run_dir: str | Path) -> dict[str, Any]:
    """The measures of a finished GCAL run folder (see the module docstring).

    Returns a JSON-serialisable dict: ``rho`` (pinwheels per Lambda^2, None when Lambda is
    undefined), ``spacing`` (Lambda in V1 unit spacings, the measured map's pixels),
    ``rho_peak_fit`` and ``spacing_peak_fit`` (the same with Stevens et al.'s Lambda),
    ``spacing_sheet`` (Lambda in sheet units), ``selectivity`` (mean), ``n_pinwheels``,
    ``stability`` ((iteration, SI) per snapshot, ending with the final map's (iteration, 1.0)),
    ``stable_from`` (the first snapshot's iteration from which SI stays > 0.9 through the last
    snapshot; None if the last snapshot's SI is <= 0.9), ``iteration`` (final),
    ``stats`` (the whole :func:`~cortexsim.analysis.analyse_map` dict), ``od_note`` and
    ``provenance``.  A folder that is not a finished GCAL run raises ConfigError.
    """
    path = Path(run_dir)
    if not path.is_dir():
        raise ConfigError(str(path), "no such folder; give a run folder written by 'cortexsim run'")
    if not (path / "run.json").is_file():
        raise ConfigError(str(path), "is not a cortexsim run folder (no run.json); "
                                     "make one with: cortexsim run scenes/gcal.toml --out DIR")
    config = run_config(path)
    if config.get("experiment", {}).get("model") != "gcal":
        raise ConfigError(str(path), f"is a {config.get('experiment', {}).get('model', 'unknown')!r} run, "
                                     "not a GCAL run (experiment.model = \"gcal\")")
    info = _read_json(path / "run.json")
    snapshots, final = load_gcal_maps(path)
    try:
        stats = analyse_map(final.field, od=None, periodic=False)
    except CortexsimError as exc:  # e.g. a map with no structure at all
        raise ConfigError(str(path / "orientation_map.npz"), f"holds no orientation map to analyse ({exc})") from None
    lam = stats["orientation_spacing"]["spectral_px"]
    density = config.get("gcal", {}).get("v1_density")
    curve = stability_curve(snapshots, final)
    try:
        lam_fit = peak_fit_spacing(final.field, periodic=False)
    except ConfigError:         # no peak to fit: undefined, as rho is without a spectral ring
        lam_fit = None
    n_pw = stats["pinwheels"]["count"]
    H, W = final.field.shape
    return {"rho": stats["pinwheels"]["density_per_hypercolumn"], "spacing": lam,
            "rho_peak_fit": None if lam_fit is None else float(n_pw * lam_fit ** 2 / ((H - 1) * (W - 1))),
            "spacing_peak_fit": lam_fit,
            "spacing_sheet": None if lam is None or not density else float(lam / density),
            "selectivity": stats["selectivity"]["mean"], "n_pinwheels": stats["pinwheels"]["count"],
            # the final map's SI against itself is 1 by definition: only snapshots can show stability
            "stability": curve, "stable_from": stable_from(curve[:-1]), "iteration": final.iteration,
            "stats": stats, "od_note": NO_OD_NOTE, "provenance": gcal_provenance(path, info, config)}
