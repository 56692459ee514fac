"""The ``[gcal]`` table of a preset (``experiment.model = "gcal"``): schema and checks.

The fields are :class:`cortexsim.models.gcal.GCAL`'s parameters (Stevens, Law,
Antolík & Bednar 2013), plus how the finished map is measured.  ``train.n_steps``
is the number of iterations.  The LGN and afferent strengths and the initial
threshold default to the paper's 14, 1.5 and 0.2 for every model, the L model
included (Stevens et al. 2013, Methods; Topographica's models/stevens.jn13/gcal.ty),
so ``config.toml`` in a run folder says what ran.
"""

from __future__ import annotations

from typing import Any

from .config import Field, non_negative, positive
from .errors import ConfigError
from .kernels.gcal_geometry import AFF_RADIUS, EXC_RADIUS, INH_RADIUS
from .memory import format_bytes, host_memory_bytes


def _in(lo: float, hi: float, *, low_open: bool = False):
    return (lambda x: lo < x <= hi) if low_open else (lambda x: lo <= x <= hi)


SCHEMA = {
    "area": Field(float, 1.0, check=_in(0, 100, low_open=True), describe="in (0, 100] sheet units",
                  doc="side of the simulated V1 square"),
    "v1_density": Field(float, 48.0, check=_in(1, 1000), describe="in [1, 1000] units per sheet unit"),
    "lgn_density": Field(float, 24.0, check=_in(1, 1000), describe="in [1, 1000] units per sheet unit"),
    "retina_density": Field(float, 24.0, check=_in(1, 1000), describe="in [1, 1000] units per sheet unit"),
    "contrast": Field(float, 100.0, check=_in(0, 1000), describe="in [0, 1000] percent"),
    "n_patterns": Field(int, 0, check=lambda v: 0 <= v <= 1000,
                        describe="an integer in [0, 1000] (0: 2 per unit area of V1)"),
    "gain_control": Field(bool, True),
    "homeostasis": Field(bool, True),
    "lgn_strength": Field(float, 14.0, check=_in(0, 1e4), describe="in [0, 10000]"),
    "aff_strength": Field(float, 1.5, check=_in(0, 1e4), describe="in [0, 10000]"),
    "exc_strength": Field(float, 1.7, check=_in(0, 1e4), describe="in [0, 10000]"),
    "inh_strength": Field(float, 1.4, check=_in(0, 1e4), describe="in [0, 10000] (the projection's |gamma_I|)"),
    "aff_lr": Field(float, 0.1, check=_in(0, 1e3), describe="in [0, 1000]"),
    "inh_lr": Field(float, 0.3, check=_in(0, 1e3), describe="in [0, 1000]"),
    "n_settle": Field(int, 16, check=lambda v: 1 <= v <= 1000, describe="an integer in [1, 1000]"),
    "theta_init": Field(float, 0.2, check=_in(-1e3, 1e3), describe="in [-1000, 1000]"),
    "smoothing": Field(float, 0.991, check=lambda x: 0 <= x < 1, describe="in [0, 1)"),
    "homeostatic_rate": Field(float, 0.01, check=_in(0, 1), describe="in [0, 1]"),
    "target_activity": Field(float, 0.024, check=non_negative, describe=">= 0"),
    # how the map is measured (cortexsim.analysis.gratings)
    "analysis_area": Field(float, 1.0, check=positive, describe="> 0 sheet units (at most gcal.area)",
                           doc="side of the central square analysed"),
    "response": Field(str, "afferent", choices=("afferent", "settled"),
                      doc="the response measured: V1's afferent response before settling, without the "
                          "threshold (Stevens et al. 2013's maps), or its settled activity"),
    "grating_frequency": Field(float, 2.4, check=_in(0, 1e3, low_open=True), describe="in (0, 1000] cycles per unit"),
    "n_orientations": Field(int, 8, check=lambda v: 8 <= v <= 180, describe="an integer in [8, 180]"),
    # 16, not 4: a unit's peak over 4 phases falls 0-29 % short of its true peak, by an amount that
    # depends on its position and the orientation (phase sampling), which moves its measured preference
    "n_phases": Field(int, 16, check=lambda v: 4 <= v <= 64, describe="an integer in [4, 64]"),
}

#: float32 numbers per V1 unit besides its fields (thresholds, averages, activities).
_PER_UNIT = 8


def check_gcal(cfg: dict[str, Any]) -> None:
    """When the preset's model is GCAL, check the [gcal] table's fields against each other and the memory."""
    g = cfg["gcal"]
    if cfg["experiment"]["model"] != "gcal":
        return
    n_v1 = round(g["area"] * g["v1_density"])
    if not 4 <= n_v1 <= 2048:
        raise ConfigError("gcal.v1_density", f"gcal.area x gcal.v1_density must give 4 to 2048 V1 units "
                                             f"per side, got {n_v1}")
    if g["analysis_area"] > g["area"]:
        raise ConfigError("gcal.analysis_area", f"must be at most gcal.area ({g['area']}), got {g['analysis_area']}")
    need = field_bytes(g)
    have = host_memory_bytes()
    if have is not None and need > 0.8 * have:
        raise ConfigError("gcal.v1_density", f"the connection fields need about {format_bytes(need)}, "
                                             f"more than this machine's memory ({format_bytes(have)}) allows")


def field_bytes(g: dict[str, Any]) -> int:
    """About how many bytes GCAL's connection fields take (float32, afferent ON+OFF and both laterals)."""
    import math

    def disk(radius: float, density: float) -> float:
        return math.pi * (radius * density) ** 2 + 4 * radius * density + 1

    n = round(g["area"] * g["v1_density"]) ** 2
    per_unit = (2 * disk(AFF_RADIUS, g["lgn_density"]) + disk(EXC_RADIUS, g["v1_density"])
                + disk(INH_RADIUS, g["v1_density"]) + _PER_UNIT)
    return int(4 * n * per_unit)
