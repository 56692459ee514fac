"""Run folders written by hand, in the runner's layout, around maps with known answers.

A real GCAL run, even a tiny one, costs ~20 s here (its kernels compile), so the default
tests of ``cortexsim analyse`` / ``cortexsim animate`` read folders made of synthetic maps
in exactly the files the runner writes (config.toml, run.json, snapshots/weights_<step>.npz,
orientation_map.npz or weights.npz); the slow tests run the real thing.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import tomli_w

from cortexsim.analysis.synthetic import bandpass_field, bandpass_od
from cortexsim.io import atomic_save_npz, atomic_write_json, atomic_write_text, versions
from cortexsim.presets import load_preset, validate_preset, with_overrides

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def _write_common(run_dir: Path, cfg: dict, n_steps: int) -> dict:
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run_dir / "config.toml", tomli_w.dumps(cfg))
    info = {"name": cfg["experiment"]["name"], "seed": cfg["experiment"]["seed"], "arch": "cpu",
            "versions": versions(), "status": "complete", "step": n_steps, "n_steps": n_steps}
    atomic_write_json(run_dir / "run.json", info)
    return {"config": cfg, "seed": info["seed"], "arch": "cpu", "versions": info["versions"]}


def gcal_map(shape: tuple[int, int] = (40, 40), wavelength: float = 10.0, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(preference, selectivity) cut from a larger periodic band-pass field, so the map is open
    (non-periodic) like GCAL's central analysis area; selectivity scaled into [0, 1]."""
    H, W = shape
    big = bandpass_field((H + 24, W + 24), wavelength, seed=seed)[12:12 + H, 12:12 + W]
    return (np.angle(big) % (2 * np.pi)) / 2, np.abs(big) / np.abs(big).max()


def write_gcal_folder(run_dir: Path, shifts: dict[int, float], n_steps: int = 40, density: float = 40.0,
                      shape: tuple[int, int] = (40, 40)) -> tuple[np.ndarray, np.ndarray]:
    """A finished GCAL run folder whose snapshot at iteration t is the final map with every
    preference shifted by ``shifts[t]`` (radians, mod pi); returns the final (preference, selectivity)."""
    cfg = copy.deepcopy(load_preset(SCENES / "gcal.toml"))
    cfg["train"]["n_steps"] = n_steps
    cfg["gcal"].update(area=1.0, v1_density=density)   # the maps below: shape = area x density
    cfg = validate_preset(cfg)
    meta = _write_common(run_dir, cfg, n_steps)
    pref, sel = gcal_map(shape)
    for t, d in shifts.items():
        atomic_save_npz(run_dir / "snapshots" / f"weights_{t:09d}.npz", meta={**meta, "step": t},
                        preference=((pref + d) % np.pi).astype(np.float32), selectivity=sel.astype(np.float32),
                        threshold=np.zeros(shape, np.float32))
    atomic_save_npz(run_dir / "orientation_map.npz", meta={**meta, "step": n_steps}, preference=pref,
                    selectivity=sel, tuning=np.zeros((8, *shape)))
    return pref, sel


def write_som_folder(run_dir: Path, steps: list[int], model: str = "som", with_od: bool = True,
                     n_steps: int = 300, final: bool = True, shape: tuple[int, int] = (16, 16)) -> dict:
    """A SOM / elastic-net run folder with cortical-map snapshots (H, W, 5) at ``steps`` (and the
    final weights.npz when ``final``); z is a band-pass OD map, or constant without ``with_od``."""
    preset = "v1_elastic_net.toml" if model == "elastic_net" else "v1_orientation_ocularity.toml"
    cfg = validate_preset(with_overrides(load_preset(SCENES / preset), **{
        "sheet.shape": list(shape), "train.n_steps": n_steps, "train.sigma": [4.0, 1.0],
        "train.epsilon": [0.5, 0.05]}))
    meta = _write_common(run_dir, cfg, n_steps)
    H, W = shape
    field = bandpass_field(shape, 6.0, seed=5)
    z = bandpass_od(shape, 8.0) if with_od else np.full(shape, 2.0)
    y, x = np.mgrid[0:H, 0:W].astype(float)
    w = np.stack([x, y, field.real, field.imag, z], axis=-1).astype(np.float32)
    (run_dir / "snapshots").mkdir(exist_ok=True)
    for t in steps:
        atomic_save_npz(run_dir / "snapshots" / f"weights_{t:09d}.npz", meta={**meta, "step": t}, weights=w)
    if final:
        atomic_save_npz(run_dir / "weights.npz", meta={**meta, "step": n_steps}, weights=w)
    return cfg
