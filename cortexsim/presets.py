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
from .kernels.modes import MODES


def _schedule(v: Any) -> bool:
    if isinstance(v, float):
        return v > 0
    return len(v) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool) and x > 0 for x in v)


def _rate(v: Any) -> bool:
    vals = [v] if isinstance(v, float) else v
    return _schedule(v) and all(x <= 1 for x in vals)


def _q(v: Any) -> bool:
    if isinstance(v, float):
        return v >= 0
    return (len(v) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
            and 0 <= v[0] <= v[1])


SCHEDULE = "a number > 0 or [initial, final] with both > 0"

SCHEMA = {
    "experiment": {
        "name": Field(str, "run", doc="name of the experiment"),
        "model": Field(str, "som", choices=("som", "elastic_net")),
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
                        check=lambda v: all(x > 0 for x in v), describe="[Lx, Ly], both > 0"),
        "periodic": Field(bool, True),
        "q": Field((float, list), 5.0, check=_q, describe="a number >= 0 or [q_min, q_max] with 0 <= q_min <= q_max"),
        "z": Field(float, 4.0, check=non_negative, describe=">= 0"),
        "z_mode": Field(str, "binary", choices=("binary", "uniform")),
        # kind = "images": local features of natural images (cortexsim.features.images)
        "images": Field(list, ["camera"], item_kind=str, length=(1, 64),
                        doc="scikit-image sample names"),
        "gain": Field(float, 8.0, check=non_negative, describe=">= 0"),
        "sigma_d": Field(float, 1.0, check=positive, describe="> 0 (pixels)"),
        "window": Field(float, 4.0, check=positive, describe="> 0 (pixels)"),
        "stride": Field(int, 2, check=lambda v: v >= 1, describe="an integer >= 1"),
    },
    "train": {
        "n_steps": Field(int, 400_000, check=lambda v: v >= 1, describe="an integer >= 1"),
        "sigma": Field((float, list), [10.0, 1.5], check=_schedule, describe=SCHEDULE),
        "epsilon": Field((float, list), [0.1, 0.02], check=_rate, describe="a number in (0, 1] or [initial, final] in (0, 1]"),
        "truncate": Field(float, 4.0, check=positive, describe="> 0"),
        "kernel_mode": Field(str, "auto", choices=MODES),
    },
    "elastic_net": {
        "k_width": Field((float, list), [2.0, 0.5], check=_schedule, describe=SCHEDULE),
        "alpha": Field((float, list), [0.2, 0.05], check=_rate, describe="a number in (0, 1] or [initial, final] in (0, 1]"),
        "beta": Field(float, 0.5, check=non_negative, describe=">= 0"),
    },
    "output": {
        "checkpoint_every": Field(int, 100_000, check=lambda v: v >= 1, describe="an integer >= 1 (steps)"),
        "snapshot_every": Field(int, 100_000, check=lambda v: v >= 1, describe="an integer >= 1 (steps)"),
        "metrics_every": Field(int, 20_000, check=lambda v: v >= 1, describe="an integer >= 1 (steps)"),
        "metrics_samples": Field(int, 2_000, check=lambda v: v >= 10, describe="an integer >= 10"),
    },
}


def validate_preset(data: dict[str, Any]) -> dict[str, Any]:
    """Validate a parsed preset; fill defaults; check cross-field constraints."""
    cfg = validate(data, SCHEMA)
    h, w = cfg["sheet"]["shape"]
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
    return cfg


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
