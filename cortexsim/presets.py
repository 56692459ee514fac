"""Experiment presets (``scenes/*.toml``) for cortical-map runs: schema and loading.

Every field is validated (see :mod:`cortexsim.config`); docs/presets.md lists
them.  Schedules are a number (constant) or a two-element list
``[initial, final]`` (eqs. [8], [10]).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from .backend import ARCH_NAMES
from .config import Field, load_toml, non_negative, positive, validate
from .errors import ConfigError
from .gcal_preset import SCHEMA as GCAL_SCHEMA
from .gcal_preset import check_gcal
from .kernels.modes import MODES
from .memory import check_map_memory

#: Both feature kinds draw the 5-D cortical vector (x, y, q cos 2phi, q sin 2phi, z).
STIMULUS_DIM = 5
#: Bound on lengths and feature scales (lattice units): far beyond any sheet, and it
#: keeps squared distances finite in the float32 kernels.
SCALE_LIMIT = 1e6


# Schedules and q are a number or a list whose items config.validate has made
# finite floats (item_kind=float); these checks see only those.
def _schedule(v: float | list[float]) -> bool:
    vals = [v] if isinstance(v, float) else v
    if not isinstance(v, float) and len(v) != 2:
        return False
    return all(0 < x <= SCALE_LIMIT for x in vals)


def _rate(v: float | list[float]) -> bool:
    vals = [v] if isinstance(v, float) else v
    return _schedule(v) and all(x <= 1 for x in vals)


def _q(v: float | list[float]) -> bool:
    if isinstance(v, float):
        return 0 <= v <= SCALE_LIMIT
    return len(v) == 2 and 0 <= v[0] <= v[1] <= SCALE_LIMIT


def _run_name(s: str) -> bool:
    # the name becomes part of the run folder's name: no path separators or control characters
    return bool(s) and s.isprintable() and not set(s) & set("/\\:")


def _image_names(v: list[str]) -> bool:
    # attribute names of skimage.data; never a private one
    return all(n.isidentifier() and not n.startswith("_") for n in v)


SCHEDULE = f"a number > 0 or [initial, final] with both > 0 (at most {SCALE_LIMIT:g})"

SCHEMA = {
    "experiment": {
        "name": Field(str, "run", check=_run_name, describe="a non-empty name without / \\ : or control characters",
                      doc="name of the experiment"),
        "model": Field(str, "som", choices=("som", "elastic_net", "gcal")),
        "seed": Field(int, 0, check=non_negative, describe="an integer >= 0"),
        "arch": Field(str, "cpu", choices=ARCH_NAMES),
    },
    "sheet": {
        "shape": Field(list, [64, 64], item_kind=int, length=2,
                       check=lambda v: all(x >= 1 for x in v), describe="[height, width], both >= 1"),
        "topology": Field(str, "torus", choices=("torus", "plane")),
        "init": Field(str, "retinotopic", choices=("random", "retinotopic")),
    },
    "features": {
        "kind": Field(str, "cortical", choices=("cortical", "images")),
        "extent": Field(list, None, item_kind=float, length=2,
                        check=lambda v: all(0 < x <= SCALE_LIMIT for x in v),
                        describe=f"[Lx, Ly], both > 0 (at most {SCALE_LIMIT:g})"),
        "periodic": Field(bool, True),
        "q": Field((float, list), 5.0, item_kind=float, check=_q,
                   describe=f"a number >= 0 or [q_min, q_max] with 0 <= q_min <= q_max (at most {SCALE_LIMIT:g})"),
        "z": Field(float, 4.0, check=lambda x: 0 <= x <= SCALE_LIMIT, describe=f">= 0 (at most {SCALE_LIMIT:g})"),
        "z_mode": Field(str, "binary", choices=("binary", "uniform")),
        # kind = "images": local features of natural images (cortexsim.features.images)
        "images": Field(list, ["camera"], item_kind=str, length=(1, 64), check=_image_names,
                        describe="names of scikit-image sample images, e.g. \"camera\"",
                        doc="scikit-image sample names"),
        "gain": Field(float, 8.0, check=lambda x: 0 <= x <= SCALE_LIMIT, describe=f">= 0 (at most {SCALE_LIMIT:g})"),
        # a Gaussian filter's kernel grows with its width: bounded so it fits any image
        "sigma_d": Field(float, 1.0, check=lambda x: 0 < x <= 1000, describe="in (0, 1000] pixels"),
        "window": Field(float, 4.0, check=lambda x: 0 < x <= 1000, describe="in (0, 1000] pixels"),
        "stride": Field(int, 2, check=lambda v: 1 <= v <= 4096, describe="an integer in [1, 4096]"),
    },
    "train": {
        "n_steps": Field(int, 400_000, check=lambda v: v >= 1, describe="an integer >= 1"),
        "sigma": Field((float, list), [10.0, 1.5], item_kind=float, check=_schedule, describe=SCHEDULE),
        "epsilon": Field((float, list), [0.1, 0.02], item_kind=float, check=_rate,
                         describe="a number in (0, 1] or [initial, final] in (0, 1]"),
        "truncate": Field(float, 4.0, check=positive, describe="> 0"),
        "kernel_mode": Field(str, "auto", choices=MODES),
    },
    "elastic_net": {
        "k_width": Field((float, list), [2.0, 0.5], item_kind=float, check=_schedule, describe=SCHEDULE),
        "alpha": Field((float, list), [0.2, 0.05], item_kind=float, check=_rate,
                       describe="a number in (0, 1] or [initial, final] in (0, 1]"),
        "beta": Field(float, 0.5, check=non_negative, describe=">= 0"),
    },
    # model = "gcal": Stevens, Law, Antolik & Bednar (2013); train.n_steps counts its iterations
    "gcal": GCAL_SCHEMA,
    "output": {
        "checkpoint_every": Field(int, 100_000, check=lambda v: v >= 1, describe="an integer >= 1 (steps)"),
        "snapshot_every": Field(int, 100_000, check=lambda v: v >= 1, describe="an integer >= 1 (steps)"),
        "metrics_every": Field(int, 20_000, check=lambda v: v >= 1, describe="an integer >= 1 (steps)"),
        # the evaluation set is held in memory and matched against every unit
        "metrics_samples": Field(int, 2_000, check=lambda v: 10 <= v <= 1_000_000,
                                 describe="an integer in [10, 1000000]"),
    },
}


def validate_preset(data: dict[str, Any]) -> dict[str, Any]:
    """Validate a parsed preset; fill defaults; check cross-field constraints."""
    cfg = validate(data, SCHEMA)
    h, w = cfg["sheet"]["shape"]
    check_map_memory("sheet.shape", f"{h} x {w} units", h * w, STIMULUS_DIM, cfg["experiment"]["arch"])
    if cfg["features"]["extent"] is None:
        # lattice units: the retina spans the sheet, one unit of x per column
        cfg["features"]["extent"] = [float(w), float(h)]
    for key in ("sigma", "epsilon"):
        v = cfg["train"][key]
        if isinstance(v, list):
            cfg["train"][key] = [float(x) for x in v]
    sig = cfg["train"]["sigma"]
    sig_i = sig if isinstance(sig, float) else sig[0]
    if sig_i > 4 * max(h, w):
        raise ConfigError("train.sigma", f"initial sigma {sig_i} is far larger than the sheet ({h}x{w}); "
                          f"allowed: up to {4 * max(h, w)}")
    if cfg["experiment"]["model"] == "elastic_net":
        _check_tension(cfg["elastic_net"])
    check_gcal(cfg)  # fills the [gcal] table's model-dependent defaults for every model; checks it for GCAL
    return cfg


def _check_tension(en: dict[str, Any]) -> None:
    # the ElasticNet model refuses this too, but only when the run starts
    pairs = [v if isinstance(v, list) else [v, v] for v in (en["alpha"], en["k_width"])]
    worst = max(a * en["beta"] * k for a, k in zip(*pairs))
    if worst > 0.25:
        raise ConfigError("elastic_net.beta", "elastic_net.alpha x elastic_net.beta x elastic_net.k_width "
                                              f"must stay <= 0.25 for a stable tension step, got {worst:.3g}")


def load_preset(path: str | Path) -> dict[str, Any]:
    """Load and validate a preset file."""
    return validate_preset(load_toml(path))


def with_overrides(cfg: dict[str, Any], **changes: Any) -> dict[str, Any]:
    """A copy of ``cfg`` with dotted-path changes, re-validated."""
    from .config import set_path

    out = copy.deepcopy(cfg)
    for dotted, value in changes.items():
        set_path(out, dotted, value)
    return validate_preset(out)
