"""SoftArm presets (TOML) and the MJCF muscle section generated from them.

A preset fixes everything about the simulated arm that is not geometry:
which degrees of freedom a controller drives, the valves' pressure range, each
joint's muscle pair (McKibben geometry, sprocket radius, neutral angle,
holding pressures), the pressure lag and creep, hysteresis, drift, encoders,
cameras and vision thresholds, and which scene geom is an obstacle to avoid.
The kinematic chain, masses, limits, table, cylinder, lights and cameras live
in ``scenes/softarm.xml`` and its includes.

``scenes/softarm/muscles.xml`` (tendons and actuators) is *generated* from the
default preset by :func:`muscles_xml` so that the scene also works standalone
(e.g. in MuJoCo's viewer); :class:`cortexsim.robot.arm.SoftArm` re-applies the preset it
is given to the compiled model, so a preset never disagrees with the physics.
Regenerate after changing the default preset::

    python -m cortexsim.robot.scene scenes/softarm.toml > scenes/softarm/muscles.xml
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cortexsim.config import Field, file_name, load_toml, non_negative, positive, resolve_preset, validate
from cortexsim.errors import ConfigError
from cortexsim.catalog import SCENES_DIR

from .muscles import PASCAL_PER_BAR, McKibbenMuscle

#: Degrees of freedom of the arm, proximal to distal.  Four joints, five DoF:
#: a two-axis shoulder (yaw, pitch), the elbow, the wrist and gripper rotation.
DOF_NAMES: tuple[str, ...] = ("shoulder_yaw", "shoulder_pitch", "elbow", "wrist", "gripper_roll")

DEFAULT_PRESET = SCENES_DIR / "softarm.toml"
THREE_DOF_PRESET = SCENES_DIR / "softarm_3dof.toml"

# Upper bound on the valves' gauge pressure; rubbertuators burst above ~7 bar.
MAX_VALVE_PRESSURE_BAR = 10.0
# Zero-force braid angle of a McKibben muscle, acos(1/sqrt(3)) = 54.7 deg.
MAX_BRAID_ANGLE_DEG = math.degrees(math.acos(1.0 / math.sqrt(3.0)))


def _joint_schema() -> dict[str, Field]:
    return {
        "sprocket_radius": Field(float, check=positive, describe="> 0 (metres)",
                                 doc="moment arm r of both muscles"),
        "diameter": Field(float, check=positive, describe="> 0 (metres)", doc="McKibben D0"),
        "rest_length": Field(float, check=positive, describe="> 0 (metres)",
                             doc="muscle length at the neutral angle"),
        "rest_braid_angle_deg": Field(float, check=lambda x: 0 < x < MAX_BRAID_ANGLE_DEG,
                                      describe=f"in (0, {MAX_BRAID_ANGLE_DEG:.1f}) degrees"),
        "neutral_angle": Field(float, default=0.0, doc="joint angle (rad) where both muscles are L0"),
        "mean_pressure": Field(float, check=non_negative, describe=">= 0 (bar)",
                               doc="initial mean pressure; held there if the DoF is not driven"),
        "pressure_difference": Field(float, default=0.0,
                                     doc="initial pressure difference; held if not driven"),
        "damping_scale": Field(float, default=1.0, check=non_negative, describe=">= 0",
                               doc="multiplies the MJCF joint damping"),
    }


def _unique_dofs(names: list[str]) -> bool:
    return len(set(names)) == len(names) and all(n in DOF_NAMES for n in names)


SCHEMA: dict[str, Any] = {
    "scene": {
        "mjcf": Field(str, default="softarm.xml", check=file_name, describe="a file name",
                      doc="MJCF file, relative to the preset (else a shipped scene of that name)"),
        "timestep": Field(float, default=0.002, check=lambda x: 0 < x <= 0.01,
                          describe="in (0, 0.01] seconds"),
    },
    "control": {
        "driven": Field(list, item_kind=str, length=(1, len(DOF_NAMES)), check=_unique_dofs,
                        describe=f"distinct names from {', '.join(DOF_NAMES)}",
                        doc="DoFs a controller commands, in this order"),
        "fixed_compliance": Field(bool, default=False,
                                  doc="if true the mean pressures stay at the preset's values"),
        "pressure_range": Field(list, item_kind=float, length=2,
                                check=lambda r: 0 <= r[0] < r[1] <= MAX_VALVE_PRESSURE_BAR,
                                describe=f"[low, high] with 0 <= low < high <= {MAX_VALVE_PRESSURE_BAR} bar"),
    },
    "joints": {name: _joint_schema() for name in DOF_NAMES},
    "muscle": {
        "law": Field(str, default="exact", choices=("exact", "linear"),
                     doc="Chou-Hannaford law exactly, or its tangent at L0"),
    },
    "pressure_dynamics": {
        "time_constant": Field(float, check=positive, describe="> 0 seconds",
                               doc="first-order lag of each muscle's pressure"),
        "creep": Field(bool, default=True, doc="slow second time constant (Fig. 7 top)"),
        "creep_time_constant": Field(float, check=positive, describe="> 0 seconds"),
        "creep_fraction": Field(float, check=lambda x: 0 <= x < 1, describe="in [0, 1)",
                                doc="share of the muscle force that follows the slow lag"),
    },
    "hysteresis": {
        "enabled": Field(bool, default=True),
        "friction_coefficient": Field(float, check=lambda x: 0 <= x < 1, describe="in [0, 1)",
                                      doc="braid friction = coefficient x muscle tension"),
        "presliding_range": Field(float, default=0.02, check=positive, describe="> 0 radians",
                                  doc="travel after a reversal until friction is fully reversed"),
        "elements": Field(int, default=4, check=lambda n: 1 <= n <= 32, describe="in [1, 32]",
                          doc="Maxwell-slip elements per joint"),
    },
    "drift": {
        "enabled": Field(bool, default=True),
        "stationary_std": Field(float, check=lambda x: 0 <= x < 0.5, describe="in [0, 0.5)",
                                doc="std of each muscle's relative gain (Ornstein-Uhlenbeck)"),
        "time_constant": Field(float, check=positive, describe="> 0 seconds",
                               doc="correlation time of the gain random walk"),
        # bounded below: the drift catches up update by update, and a vanishing
        # period would never catch up
        "update_period": Field(float, default=0.1, check=lambda x: 0.001 <= x <= 3600,
                               describe="in [0.001, 3600] seconds"),
        "aging_rate": Field(float, default=0.0, check=lambda x: 0 <= x <= 10, describe="in [0, 10] per hour",
                            doc="mean relative gain lost per hour of simulated time (rubber fatigue; 0: off)"),
        "aging_spread": Field(float, default=0.5, check=lambda x: 0 <= x <= 2, describe="in [0, 2]",
                              doc="relative spread of the muscles' ageing rates"),
    },
    # A scene geom the arm must not touch (path planning, robot/obstacles.py); "" = none.
    "obstacle": {
        "geom": Field(str, default="", check=lambda s: len(s) <= 100 and (s == "" or s.isprintable()),
                      describe="a geom name of the scene (or \"\" for none)",
                      doc="MJCF geom the arm must not touch"),
        "clearance": Field(float, default=0.015, check=lambda x: 0 <= x <= 0.2, describe="in [0, 0.2] metres",
                           doc="distance to the obstacle that the learned free space keeps"),
    },
    "encoders": {
        "counts_per_revolution": Field(int, default=0, check=lambda n: n >= 0, describe=">= 0",
                                       doc="optical encoder resolution; 0 = ideal"),
    },
    "cameras": {
        "names": Field(list, item_kind=str, length=2, default=["cam_left", "cam_right"]),
        "width": Field(int, default=320, check=lambda n: 16 <= n <= 640, describe="in [16, 640] pixels"),
        "height": Field(int, default=240, check=lambda n: 16 <= n <= 480, describe="in [16, 480] pixels"),
        "jpeg_quality": Field(int, default=90, check=lambda n: 1 <= n <= 100, describe="in [1, 100]"),
    },
    "vision": {
        "hue_half_width_deg": Field(float, default=20.0, check=lambda x: 0 < x <= 90,
                                    describe="in (0, 90] degrees", doc="red = hue within this of 0"),
        "min_saturation": Field(int, default=120, check=lambda n: 0 <= n <= 255, describe="in [0, 255]"),
        "min_value": Field(int, default=60, check=lambda n: 0 <= n <= 255, describe="in [0, 255]"),
        "min_area": Field(int, default=6, check=lambda n: n >= 1, describe=">= 1 pixels",
                          doc="fewer red pixels than this = not visible"),
    },
}


@dataclass(frozen=True)
class JointMuscles:
    """The agonist-antagonist pair of one DoF (both muscles are identical)."""

    name: str
    muscle: McKibbenMuscle
    sprocket_radius: float
    neutral_angle: float

    def lengths_at_zero(self) -> tuple[float, float]:
        """Agonist and antagonist lengths at q = 0.

        ``L_ag = L0 - r (q - qn)`` shortens as q grows (it pulls q up),
        ``L_ant = L0 + r (q - qn)`` lengthens.
        """
        r, qn, L0 = self.sprocket_radius, self.neutral_angle, self.muscle.rest_length
        return L0 + r * qn, L0 - r * qn


def beside_or_shipped(base: Path, name: str, field: str) -> Path:
    """The file ``name`` relative to the folder ``base`` (a preset's), else the shipped one of that name.

    So a copy of a shipped preset, edited elsewhere, still finds ``softarm.xml``
    or ``softarm_3dof.toml``.  ``field`` is named if ``name`` is no usable path.
    """
    try:
        own, shipped = (base / name).resolve(), (SCENES_DIR / name).resolve()
    except (OSError, ValueError, RuntimeError):  # a NUL byte, a symlink loop
        raise ConfigError(field, f"is not a usable file name: {name!r}") from None
    return own if own.exists() or not shipped.exists() else shipped


def load_preset(path: str | Path = DEFAULT_PRESET) -> dict[str, Any]:
    """Read and validate a preset; resolve ``scene.mjcf`` to an absolute path."""
    path = resolve_preset(path)
    data = validate(load_toml(path), SCHEMA)
    mjcf = beside_or_shipped(path.parent, data["scene"]["mjcf"], "scene.mjcf")
    if not mjcf.is_file():
        raise ConfigError("scene.mjcf", f"file not found: {mjcf}")
    data["scene"]["mjcf"] = str(mjcf)
    data["preset_path"] = str(path.resolve())
    _check_cross_fields(data)
    return data


def _check_cross_fields(p: dict[str, Any]) -> None:
    low, high = p["control"]["pressure_range"]
    for name in DOF_NAMES:
        j = p["joints"][name]
        if not low <= j["mean_pressure"] <= high:
            raise ConfigError(f"joints.{name}.mean_pressure", f"must be within control.pressure_range "
                                                              f"[{low:g}, {high:g}], got {j['mean_pressure']:g}")
        for side, value in (("agonist", j["mean_pressure"] + j["pressure_difference"] / 2),
                            ("antagonist", j["mean_pressure"] - j["pressure_difference"] / 2)):
            if not low <= value <= high:
                raise ConfigError(f"joints.{name}.pressure_difference",
                                  f"puts the {side} at {value:g} bar, outside control.pressure_range "
                                  f"[{low:g}, {high:g}]")
    pd = p["pressure_dynamics"]
    if pd["creep"] and pd["creep_time_constant"] <= pd["time_constant"]:
        raise ConfigError("pressure_dynamics.creep_time_constant",
                          f"must exceed pressure_dynamics.time_constant ({pd['time_constant']:g} s), "
                          f"got {pd['creep_time_constant']:g}")


def joint_muscles(preset: dict[str, Any]) -> dict[str, JointMuscles]:
    """The muscle pair of every DoF, built from the preset's ``joints`` tables."""
    out = {}
    for name in DOF_NAMES:
        j = preset["joints"][name]
        muscle = McKibbenMuscle(j["diameter"], j["rest_length"], math.radians(j["rest_braid_angle_deg"]))
        out[name] = JointMuscles(name, muscle, j["sprocket_radius"], j["neutral_angle"])
    return out


def creep_shares(preset: dict[str, Any]) -> tuple[float, float]:
    """Force shares of the fast and the slow (creep) actuator of each muscle."""
    pd = preset["pressure_dynamics"]
    c = pd["creep_fraction"] if pd["creep"] else 0.0
    return 1.0 - c, c


def muscle_names(dof: str) -> tuple[str, str]:
    return f"{dof}_agonist", f"{dof}_antagonist"


def actuator_names(dof: str) -> tuple[str, str, str, str]:
    """``(agonist_fast, agonist_creep, antagonist_fast, antagonist_creep)``."""
    ag, ant = muscle_names(dof)
    return f"{ag}_fast", f"{ag}_creep", f"{ant}_fast", f"{ant}_creep"


def linear_gain(pair: JointMuscles, length_at_zero: float, share: float) -> tuple[float, float]:
    """Affine MuJoCo gain ``(g0, g1)`` with ``force = (g0 + g1 l) * P_bar``.

    ``l`` is the tendon length ``-+ r q``, the muscle length is
    ``L = L(q=0) + l``.  The gain is negative because MuJoCo's positive
    actuator force lengthens the tendon, and a muscle only shortens it.
    """
    c0, c1 = pair.muscle.linear_coefficients()
    scale = -share * pair.muscle.area * PASCAL_PER_BAR
    return scale * (c0 + c1 * (length_at_zero - pair.muscle.rest_length)), scale * c1


def muscles_xml(preset: dict[str, Any]) -> str:
    """MJCF ``<tendon>`` and ``<actuator>`` sections for the preset's muscles."""
    low, high = preset["control"]["pressure_range"]
    pd = preset["pressure_dynamics"]
    fast_share, creep_share = creep_shares(preset)
    tendons, actuators = [], []
    for name, pair in joint_muscles(preset).items():
        r = pair.sprocket_radius
        for muscle, coef, l0 in zip(muscle_names(name), (-r, r), pair.lengths_at_zero()):
            tendons.append(f'    <fixed name="{muscle}"><joint joint="{name}" coef="{coef:.6g}"/></fixed>')
            for suffix, share, tau in (("fast", fast_share, pd["time_constant"]),
                                       ("creep", creep_share, pd["creep_time_constant"])):
                g0, g1 = linear_gain(pair, l0, share)
                actuators.append(
                    f'    <general name="{muscle}_{suffix}" tendon="{muscle}" dyntype="filterexact" '
                    f'dynprm="{tau:.6g}" gaintype="affine" gainprm="{g0:.9g} {g1:.9g} 0" '
                    f'ctrlrange="{low:g} {high:g}" forcerange="-1e6 0"/>')
    return ("<!-- Generated by `python -m cortexsim.robot.scene scenes/softarm.toml`; do not edit by hand. -->\n"
            "<mujoco>\n  <tendon>\n" + "\n".join(tendons) + "\n  </tendon>\n"
            "  <actuator>\n" + "\n".join(actuators) + "\n  </actuator>\n</mujoco>\n")


if __name__ == "__main__":
    sys.stdout.write(muscles_xml(load_preset(sys.argv[1] if len(sys.argv) > 1 else DEFAULT_PRESET)))
