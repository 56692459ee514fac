"""Controller presets (``scenes/robot_*.toml``): the arm, the workspace and the controller.

Sections: ``arm`` (which SoftArm preset, switches for its hysteresis,
drift and creep, and the muscles' slow ageing, off by default),
``workspace`` (the pressure box that bounds both the targets and the
commands; the movement protocol), ``controller`` (its kind
and parameters; one schema per kind).  Validated with
:func:`cortexsim.config.validate`, so every error names its field.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cortexsim.config import Field, file_name, load_toml, positive, resolve_preset, validate
from cortexsim.errors import ConfigError
from cortexsim.memory import check_map_memory

from ..scene import DOF_NAMES, SCENES_DIR, beside_or_shipped, load_preset

KINDS = ("trn", "kohonen", "dls")
#: The TRN's corrections as Schulten & Zeller's eq. [3] alone, without the measured-Jacobian probes
#: and restarts that ``scenes/robot_trn.toml`` turns on: for experiments whose point is the map's own
#: accuracy, or whose stored runs were made before (the long-drift runs).
EQ3_CORRECTIONS_ONLY = {"correction_probes": 0, "correction_restarts": 0}


def _pair(describe: str = "[initial, final], both > 0") -> Field:
    return Field(list, item_kind=float, length=2, check=lambda v: min(v) > 0, describe=describe)


def _rate() -> Field:
    return Field(list, item_kind=float, length=2, check=lambda v: 0 < min(v) and max(v) <= 1,
                 describe="[initial, final] in (0, 1]")


_COMMON = {
    "kind": Field(str, choices=KINDS),
    "n_corrections": Field(int, default=4, check=lambda n: 0 <= n <= 50, describe="in [0, 50]",
                           doc="corrective movements after the coarse one (eq. [3]; Kohonen: iterations)"),
    "tolerance_px": Field(float, default=0.3, check=lambda x: x >= 0, describe=">= 0",
                          doc="stop correcting once the gripper is this close to the target (px)"),
}

CONTROLLER_SCHEMAS: dict[str, dict[str, Field]] = {
    "trn": {
        **_COMMON,
        "n_units": Field(int, default=200, check=lambda n: 2 <= n <= 5000, describe="in [2, 5000]"),
        "n_steps": Field(int, default=600, check=positive, describe="> 0",
                         doc="learning steps over which all schedules anneal"),
        "cooperation": Field(str, default="rank", choices=("rank", "graph", "none")),
        "lam": _pair(), "epsilon": _rate(), "coop_range": _pair(),
        "theta_epsilon": _rate(), "jacobian_epsilon": _rate(),
        "explore": Field(list, item_kind=float, length=2, check=lambda v: min(v) > 0,
                         describe="[initial, final] > 0 (bar)",
                         doc="std of the exploratory pressure added to the training correction"),
        "continued_coop_range": Field(float, default=3.0, check=positive, describe="> 0 (ranks)",
                                      doc="cooperation range of continued learning during use"),
        "n_average": Field(int, default=1, check=lambda n: n >= 1, describe=">= 1",
                           doc="units whose motor responses are averaged after training"),
        "correction_jacobian": Field(str, default="target", choices=("target", "current"),
                                     doc="whose Jacobian drives the corrections: the units nearest the "
                                         "target (eq. [3] as published) or those nearest the gripper's "
                                         "current position, re-ranked after every correction"),
        "correction_average": Field(int, default=0, check=lambda n: n >= 0, describe=">= 0 (0: n_average)",
                                    doc="units whose Jacobians are averaged for the corrections "
                                        "(0: the movement's n_average)"),
        "correction_update": Field(str, default="fixed", choices=("fixed", "secant"),
                                   doc="the corrections' Jacobian as the map gives it, or corrected "
                                       "within the movement by Broyden's secant update"),
        "correction_restarts": Field(int, default=0, check=lambda n: 0 <= n <= 10, describe="in [0, 10]",
                                     doc="a reach that stalled above 1 px starts again, up to this many times, "
                                         "from a nearby unit's coarse move elsewhere in command space"),
        "correction_box": Field(bool, default=False,
                                doc="solve each correction as a least-squares problem inside the "
                                    "command box (a DoF at its limit leaves the others to do the rest)"),
        "correction_probes": Field(int, default=0, check=lambda n: 0 <= n <= 10, describe="in [0, 10]",
                                   doc="a series of corrections that ended above 1 px measures the arm's "
                                       "Jacobian by moving each DoF by probe_bar, and a new series follows "
                                       "with its damped inverse; up to this many times (0: off), before restarts"),
        "probe_bar": Field(float, default=0.3, check=lambda x: 0 < x <= 2, describe="in (0, 2] bar",
                           doc="size of each probing move of correction_probes"),
        "correction_gain": Field(float, default=1.0, check=lambda x: 0 < x <= 1, describe="in (0, 1]",
                                 doc="fraction of eq. [3]'s correction applied per step"),
        "backtrack": Field(bool, default=False,
                           doc="halve the correction gain whenever a correction increased the error"),
        "shared_correction": Field(float, default=0.0, check=lambda x: 0 <= x <= 1, describe="in [0, 1]",
                                   doc="rate of the shared output offset learned during use (0: none)"),
        "shared_max_px": Field(float, default=2.0, check=positive, describe="> 0 (px)",
                               doc="only movements that ended this close teach the shared offset"),
        "continued_jacobians": Field(bool, default=True,
                                     doc="continued learning also updates the Jacobians from the "
                                         "movement's displacements (False: only theta and the offset)"),
        "continued_rate_floor": Field(float, default=0.0, check=lambda x: 0 <= x <= 1, describe="in [0, 1]",
                                      doc="floor of eps_theta and eps_A during continued learning"),
    },
    "kohonen": {
        **_COMMON,
        "shape": Field(list, item_kind=int, length=2, check=lambda v: min(v) >= 2, describe="[H, W], >= 2"),
        "n_steps": Field(int, default=3000, check=positive, describe="> 0"),
        "sigma": _pair(), "epsilon": _rate(),
        # bounded: the map matches in float32, where squared distances of larger vectors overflow
        "visual_weight": Field(float, default=1.0, check=lambda x: 0 < x <= 1e6, describe="in (0, 1e6]",
                               doc="scale of r against Theta in the sensory vector U = [r, Theta]"),
    },
    "dls": {
        **_COMMON,
        "damping": Field(float, default=0.02, check=positive, describe="> 0 (m)",
                         doc="lambda of damped least squares"),
        "ik_iterations": Field(int, default=100, check=positive, describe="> 0"),
    },
}

SCHEMA = {
    "arm": {
        "preset": Field(str, default="softarm_3dof.toml", check=file_name, describe="a file name",
                        doc="SoftArm preset, relative to this file (else a shipped preset of that name)"),
        "hysteresis": Field(bool, default=True),
        "drift": Field(bool, default=True),
        "creep": Field(bool, default=True),
        "aging_rate": Field(float, default=0.0, check=lambda x: 0 <= x <= 10, describe="in [0, 10] per hour",
                            doc="slow monotone ageing of the muscles: mean relative gain lost per hour of "
                                "simulated time (0: off; robot/drift.py)"),
        "aging_spread": Field(float, default=0.5, check=lambda x: 0 <= x <= 2, describe="in [0, 2]",
                              doc="relative spread of the muscles' ageing rates (agonist and antagonist "
                                  "age differently, so the joints' equilibria move)"),
    },
    "workspace": {
        "pressure_low": Field(list, item_kind=float, length=(1, 5), doc="per driven DoF (bar)"),
        "pressure_high": Field(list, item_kind=float, length=(1, 5), doc="per driven DoF (bar)"),
        "command_margin": Field(float, default=1.0, check=lambda x: x >= 0, describe=">= 0 bar",
                                doc="commands may exceed the target box by this much (hysteresis, drift)"),
        # each movement simulates up to this long: bounded so a typo cannot stall training
        "settle_time": Field(float, default=2.5, check=lambda x: 0 < x <= 60, describe="in (0, 60] s"),
        "settle_tolerance": Field(float, default=2e-3, check=positive, describe="> 0 m/s"),
    },
}


def load_settings(path: str | Path | dict[str, Any]) -> dict[str, Any]:
    """Read and validate a controller preset; adds ``arm_preset`` (the validated SoftArm preset dict)."""
    if isinstance(path, dict):
        raw, base = path, SCENES_DIR
    else:
        path = resolve_preset(path)
        raw, base = load_toml(path), path.resolve().parent
    raw = dict(raw)
    ctrl = raw.pop("controller", {})
    if not isinstance(ctrl, dict):
        raise ConfigError("controller", f"must be a table, got {ctrl!r}")
    kind = ctrl.get("kind")
    if kind not in KINDS:
        raise ConfigError("controller.kind", f"must be one of {', '.join(KINDS)}, got {kind!r}")
    out = validate(raw, SCHEMA)
    out["controller"] = validate(ctrl, CONTROLLER_SCHEMAS[kind], "controller")
    name = out["arm"]["preset"]
    arm_path = beside_or_shipped(base, name, "arm.preset")
    try:
        arm = load_preset(arm_path)
    except ConfigError as err:  # an error inside the arm's preset: say which file it is in
        raise ConfigError("arm.preset", f"{name!r}: {err}") from None
    arm["hysteresis"]["enabled"] = out["arm"]["hysteresis"]
    arm["drift"]["enabled"] = out["arm"]["drift"]
    arm["pressure_dynamics"]["creep"] = out["arm"]["creep"]
    arm["drift"]["aging_rate"] = out["arm"]["aging_rate"]
    arm["drift"]["aging_spread"] = out["arm"]["aging_spread"]
    _check_workspace(out["workspace"], arm)
    if kind == "trn":
        c = out["controller"]
        for key in ("n_average", "correction_average"):
            if c[key] > c["n_units"]:
                raise ConfigError(f"controller.{key}", f"must be at most n_units ({c['n_units']}), got {c[key]}")
    if kind == "kohonen":
        h, w = out["controller"]["shape"]
        # sensory vector: 4 camera coordinates, the joint angles and the commands (at most 14)
        check_map_memory("controller.shape", f"{h} x {w} units", h * w, 4 + 2 * len(DOF_NAMES))
    out["arm_preset"] = arm
    return out


def _check_workspace(w: dict[str, Any], arm: dict[str, Any]) -> None:
    """The target box against the arm: one entry per driven DoF, low < high, within the valves' span."""
    n = len(arm["control"]["driven"])
    lo, hi = arm["control"]["pressure_range"]
    span = hi - lo
    for key in ("pressure_low", "pressure_high"):
        if len(w[key]) != n:
            raise ConfigError(f"workspace.{key}", f"need {n} values (one per driven DoF of the arm), "
                                                  f"got {len(w[key])}")
        for i, v in enumerate(w[key]):
            if not -span <= v <= span:
                raise ConfigError(f"workspace.{key}[{i}]", f"must be within [-{span:g}, {span:g}] bar "
                                                           f"(the arm's pressure range), got {v:g}")
    for i, (a, b) in enumerate(zip(w["pressure_low"], w["pressure_high"])):
        if not a < b:
            raise ConfigError(f"workspace.pressure_high[{i}]",
                              f"must exceed workspace.pressure_low[{i}] ({a:g}), got {b:g}")


def pressure_box(settings: dict[str, Any]) -> np.ndarray:
    """The targets' pressure box, (n, 2) of [low, high] per driven DoF."""
    w = settings["workspace"]
    return np.stack([w["pressure_low"], w["pressure_high"]], axis=1).astype(np.float64)


def command_box(settings: dict[str, Any]) -> np.ndarray:
    """Where commands are clipped: the target box widened by ``command_margin``, within the valves' range."""
    span = np.diff(settings["arm_preset"]["control"]["pressure_range"])[0]
    m = settings["workspace"]["command_margin"]
    return np.clip(pressure_box(settings) + np.array([-m, m]), -span, span)


def preset_path(kind: str) -> Path:
    """The shipped preset of a controller kind: ``scenes/robot_<kind>.toml``."""
    if kind not in KINDS:
        raise ConfigError("controller", f"must be one of {', '.join(KINDS)} or a preset file, got {kind!r}")
    return SCENES_DIR / f"robot_{kind}.toml"
