"""The simulated SoftArm: pressures in, encoder angles and camera pixels out.

Each DoF ``j`` has an agonist and an antagonist McKibben muscle on a sprocket of radius
``r`` (Schulten & Zeller, Fig. 6).  A command ``(p_mean_j, dp_j)`` sets the valve pressures

    P_ag = p_mean + dp / 2,   P_ant = p_mean - dp / 2   (each clipped to the valve range),

so the difference drives the joint and the mean sets its stiffness.  Each
muscle is a MuJoCo fixed tendon of length ``-+ r q`` and two pull-only
actuators with first-order pressure dynamics (``dyntype="filterexact"``):

    dP_fast/dt = (P_cmd - P_fast) / tau,   dP_creep/dt = (P_cmd - P_creep) / tau_creep,
    T = g(t) F_McK(P_eff, L),   P_eff = (1 - c) P_fast + c P_creep,

``F_McK`` the Chou-Hannaford law (:mod:`cortexsim.robot.muscles`), ``c`` the creep
fraction (Fig. 7 top: a quick response followed by a slow relaxation),
``g(t)`` the drifting gain (:mod:`cortexsim.robot.drift`, Fig. 7 bottom).  Hysteresis
(Fig. 7 middle) is dry friction in each muscle's braid, proportional to its
tension, ``tau_max = mu r (T_ag + T_ant)``, applied through a Maxwell-slip model
(:mod:`cortexsim.robot.hysteresis`) so that the joint truly sticks.
With the exact law the actuator gain is re-linearised at the current length
every step, so the force equals ``F_McK`` exactly at each step's state.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

import mujoco
import numpy as np

from cortexsim.errors import ConfigError, CortexsimError

from .actuation import MuscleTable
from .drift import GainDrift
from .hysteresis import MaxwellSlip
from .scene import (DEFAULT_PRESET, DOF_NAMES, actuator_names, creep_shares, joint_muscles,
                    load_preset, muscle_names)

if TYPE_CHECKING:
    from .cameras import StereoCameras
    from .vision import RedThreshold


def _deprecated_alias(old: str, new: str) -> Callable[..., Any]:
    """A SoftArm method ``old`` that warns and calls ``new`` (the name that says what it returns)."""
    def alias(self: "SoftArm", *args: Any, **kwargs: Any) -> Any:
        warnings.warn(f"SoftArm.{old}() is deprecated; use SoftArm.{new}()", DeprecationWarning, stacklevel=2)
        return getattr(self, new)(*args, **kwargs)
    alias.__name__ = alias.__qualname__ = old
    alias.__doc__ = f"Deprecated alias of :meth:`{new}`."
    return alias


def _aging_rng(seed: int | None) -> np.random.Generator:
    """The stream of the muscles' ageing rates: separate from the drift's wander."""
    return np.random.default_rng(None if seed is None else [int(seed), 0xA6E])


class CommandError(CortexsimError, ValueError):
    """A pressure command has the wrong length or is not finite."""


@dataclass(frozen=True)
class SettleResult:
    settled: bool
    time: float  # simulated seconds spent


class SoftArm:
    """Pneumatic 5-DoF arm in MuJoCo, driven by muscle pressures.

    Parameters
    ----------
    preset:
        Path of a TOML preset (``scenes/softarm.toml``,
        ``scenes/softarm_3dof.toml``) or an already validated preset dict.
    """

    def __init__(self, preset: str | Path | dict[str, Any] = DEFAULT_PRESET):
        self.preset = preset if isinstance(preset, dict) else load_preset(preset)
        p = self.preset
        self.model = mujoco.MjModel.from_xml_path(p["scene"]["mjcf"])
        self.model.opt.timestep = p["scene"]["timestep"]
        self.data = mujoco.MjData(self.model)
        self.driven_joints: tuple[str, ...] = tuple(p["control"]["driven"])
        self.fixed_compliance: bool = p["control"]["fixed_compliance"]
        self.pressure_range: tuple[float, float] = tuple(p["control"]["pressure_range"])
        self._pairs = joint_muscles(p)
        self._index_model()
        self._apply_preset()
        self.drift = GainDrift(len(self._tendon_ids), p["drift"]["stationary_std"],
                               p["drift"]["time_constant"], p["drift"]["update_period"],
                               p["drift"]["enabled"], aging_rate=p["drift"].get("aging_rate", 0.0),
                               aging_spread=p["drift"].get("aging_spread", 0.5))
        h = p["hysteresis"]
        self.hysteresis = MaxwellSlip(len(DOF_NAMES), h["elements"], h["presliding_range"], h["enabled"])
        self._external_torque = np.zeros(len(DOF_NAMES))
        self._radius = np.array([self._pairs[n].sprocket_radius for n in DOF_NAMES])
        self._cameras = None
        self._threshold = None
        self.reset(0)

    # ------------------------------------------------------------------ setup
    def _id(self, kind: mujoco.mjtObj, name: str) -> int:
        i = mujoco.mj_name2id(self.model, kind, name)
        if i < 0:
            raise ConfigError("scene.mjcf", f"the scene has no {kind.name[6:].lower()} named {name!r}")
        return i

    def _index_model(self) -> None:
        m, J, T, A = self.model, mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_TENDON, mujoco.mjtObj.mjOBJ_ACTUATOR
        self._joint_ids = np.array([self._id(J, n) for n in DOF_NAMES])
        self._qpos_adr = m.jnt_qposadr[self._joint_ids]
        self._dof_adr = m.jnt_dofadr[self._joint_ids]
        self._driven_idx = np.array([DOF_NAMES.index(n) for n in self.driven_joints])
        # Muscle order: (dof0 agonist, dof0 antagonist, dof1 agonist, ...).
        self._tendon_ids = np.array([self._id(T, mn) for d in DOF_NAMES for mn in muscle_names(d)])
        names = [actuator_names(d) for d in DOF_NAMES]
        self._fast_ids = np.array([self._id(A, a) for n in names for a in (n[0], n[2])])
        self._creep_ids = np.array([self._id(A, a) for n in names for a in (n[1], n[3])])
        self._fast_act = m.actuator_actadr[self._fast_ids]
        self._creep_act = m.actuator_actadr[self._creep_ids]
        self._site = self._id(mujoco.mjtObj.mjOBJ_SITE, "gripper_site")
        self._marker_geom = self._id(mujoco.mjtObj.mjOBJ_GEOM, "gripper_marker")
        self._base_damping = m.dof_damping[self._dof_adr].copy()
        # Fingers (slide joints with a spring servo), if the scene has them.
        fingers = [mujoco.mj_name2id(m, J, n) for n in ("finger_left", "finger_right")]
        self._finger_joints = np.array(fingers) if min(fingers) >= 0 else None
        if self._finger_joints is not None:
            self._finger_qpos = m.jnt_qposadr[self._finger_joints]
            self._finger_rest = m.qpos_spring[self._finger_qpos].copy()

    def _apply_preset(self) -> None:
        """Write the preset's muscles into the compiled model (it overrides muscles.xml)."""
        m, p = self.model, self.preset
        low, high = self.pressure_range
        pd = p["pressure_dynamics"]
        self._share_fast, self._share_creep = creep_shares(p)
        self._muscles = MuscleTable.from_preset(p, self._pairs, m.jnt_range[self._joint_ids])
        for k, name in enumerate(DOF_NAMES):
            r = self._pairs[name].sprocket_radius
            # Fixed tendon length = coef * q: the sprocket's moment arm.
            for t, coef in zip(self._tendon_ids[2 * k:2 * k + 2], (-r, r)):
                m.wrap_prm[m.tendon_adr[t]] = coef
            m.dof_damping[self._dof_adr[k]] = self._base_damping[k] * p["joints"][name]["damping_scale"]
        for ids, tau in ((self._fast_ids, pd["time_constant"]), (self._creep_ids, pd["creep_time_constant"])):
            m.actuator_dynprm[ids, 0] = tau
            m.actuator_ctrlrange[ids] = (low, high)
            m.actuator_gainprm[ids, 1:3] = 0.0  # the length dependence is applied per step
        self._mu = p["hysteresis"]["friction_coefficient"] if p["hysteresis"]["enabled"] else 0.0
        self._counts = p["encoders"]["counts_per_revolution"]

    # ------------------------------------------------------------- simulation
    def reset(self, seed: int | None = 0) -> None:
        """Back to the neutral pose with the preset's initial pressures, at rest.

        ``seed`` seeds the drift's random walk (and, in a separate stream, the
        muscles' ageing rates); the same seed and commands give bit-identical
        trajectories.
        """
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        if self._finger_joints is not None:
            m.qpos_spring[self._finger_qpos] = self._finger_rest
        self.drift.reset(np.random.default_rng(seed), _aging_rng(seed))
        self._external_torque[:] = 0.0
        for k, name in enumerate(DOF_NAMES):
            d.qpos[self._qpos_adr[k]] = self._pairs[name].neutral_angle
        self.hysteresis.reset(d.qpos[self._qpos_adr])
        j = self.preset["joints"]
        mean = np.array([j[n]["mean_pressure"] for n in DOF_NAMES])
        diff = np.array([j[n]["pressure_difference"] for n in DOF_NAMES])
        self._hold_mean = mean
        self._set_pressures(mean, diff)
        # Start with the pressures already established (valves opened long ago).
        d.act[self._fast_act] = d.ctrl[self._fast_ids]
        d.act[self._creep_act] = d.ctrl[self._creep_ids]
        mujoco.mj_forward(m, d)
        self._update_muscles()
        self.settle(max_time=5.0, tolerance=1e-3)
        d.time = 0.0
        self.drift.reset(np.random.default_rng(seed), _aging_rng(seed))

    def _set_pressures(self, mean: np.ndarray, diff: np.ndarray) -> np.ndarray:
        low, high = self.pressure_range
        muscle = np.clip(np.stack([mean + diff / 2.0, mean - diff / 2.0], axis=1), low, high)
        flat = muscle.reshape(-1)  # (dof0 ag, dof0 ant, ...), the muscle order
        self.data.ctrl[self._fast_ids] = flat
        self.data.ctrl[self._creep_ids] = flat
        return muscle

    def _validated(self, values: Any, what: str) -> np.ndarray:
        arr = np.asarray(values, dtype=float)
        n = len(self.driven_joints)
        if arr.shape != (n,):
            raise CommandError(f"{what}: need {n} values (one per driven DoF "
                               f"{', '.join(self.driven_joints)}), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise CommandError(f"{what}: must be finite, got {arr.tolist()}")
        return arr

    def command(self, mean_pressures: Sequence[float] | None,
                pressure_differences: Sequence[float]) -> np.ndarray:
        """Set the valves of the driven DoFs (bar); returns the clipped ``(n, 2)`` muscle pressures.

        ``P_ag = p_mean + dp/2`` and ``P_ant = p_mean - dp/2``, each clipped to
        :attr:`pressure_range`.  With a fixed-compliance preset pass ``None``
        for ``mean_pressures`` (the preset's means are kept).  DoFs that are
        not driven keep the preset's holding pressures.
        """
        diff_driven = self._validated(pressure_differences, "pressure_differences")
        if self.fixed_compliance:
            if mean_pressures is not None:
                given = self._validated(mean_pressures, "mean_pressures")
                if not np.allclose(given, self._hold_mean[self._driven_idx]):
                    raise CommandError("mean_pressures: this preset has fixed compliance; pass None "
                                       f"(the means stay at {self._hold_mean[self._driven_idx].tolist()} bar)")
            mean_driven = self._hold_mean[self._driven_idx]
        else:
            if mean_pressures is None:
                raise CommandError("mean_pressures: required (the preset has variable compliance)")
            mean_driven = self._validated(mean_pressures, "mean_pressures")
        j = self.preset["joints"]
        mean = self._hold_mean.copy()
        diff = np.array([j[n]["pressure_difference"] for n in DOF_NAMES])
        mean[self._driven_idx] = mean_driven
        diff[self._driven_idx] = diff_driven
        return self._set_pressures(mean, diff)[self._driven_idx]

    def _update_muscles(self) -> None:
        """Set each actuator's gain to the McKibben law at the current length; apply the friction."""
        m, d = self.model, self.data
        L = self._muscles.L_zero + d.ten_length[self._tendon_ids]
        per_bar = np.maximum(self._muscles.tension_per_bar(L), 0.0) * self.drift.gains  # tension per bar, >= 0
        m.actuator_gainprm[self._fast_ids, 0] = -self._share_fast * per_bar
        m.actuator_gainprm[self._creep_ids, 0] = -self._share_creep * per_bar
        p_eff = self._share_fast * d.act[self._fast_act] + self._share_creep * d.act[self._creep_act]
        tension = (per_bar * p_eff).reshape(-1, 2).sum(axis=1)
        friction = self.hysteresis.torque(d.qpos[self._qpos_adr], self._mu * self._radius * tension)
        d.qfrc_applied[self._dof_adr] = friction + self._external_torque

    def _dof_indices(self, dofs: Sequence[str] | None) -> np.ndarray:
        if dofs is None:
            return np.arange(len(DOF_NAMES))
        if not set(dofs) <= set(DOF_NAMES):
            raise ValueError(f"dofs: unknown {sorted(set(dofs) - set(DOF_NAMES))}; the arm's DoFs are {DOF_NAMES}")
        return np.array([DOF_NAMES.index(n) for n in dofs], dtype=int)

    def joint_ranges(self, dofs: Sequence[str] | None = None) -> np.ndarray:
        """``(n, 2)`` joint limits (rad) of ``dofs`` (default: all five, in DOF_NAMES order)."""
        return self.model.jnt_range[self._joint_ids[self._dof_indices(dofs)]].copy()

    def set_joint_angles(self, angles: Sequence[float], dofs: Sequence[str] | None = None,
                         forward: bool = True) -> None:
        """Put ``dofs`` (default: all five) at ``angles`` (rad) kinematically, as a perfect
        servo would, and recompute positions (``mj_forward``) unless ``forward`` is False.

        Velocities, pressures and the hysteresis sliders are left as they are: :meth:`reset`
        before using the arm physically again.  For tests, kinematic training and tools.
        """
        idx = self._dof_indices(dofs)
        q = np.asarray(angles, dtype=float)
        if q.shape != idx.shape:
            raise ValueError(f"angles: need {len(idx)} values, got shape {q.shape}")
        self.data.qpos[self._qpos_adr[idx]] = q
        if forward:
            mujoco.mj_forward(self.model, self.data)

    def set_muscle_pressures(self, pressures: np.ndarray) -> None:
        """Set the muscles' pressure states (bar, ``(5, 2)`` agonist/antagonist, the fast and the
        creeping part alike: established long ago) and recompute the forces (:meth:`forward`).
        The valve commands are not changed.  For tests and tools."""
        p = np.asarray(pressures, dtype=float)
        if p.shape != (len(DOF_NAMES), 2):
            raise ValueError(f"pressures: need shape ({len(DOF_NAMES)}, 2), got {p.shape}")
        self.data.act[self._fast_act] = p.reshape(-1)
        self.data.act[self._creep_act] = p.reshape(-1)
        self.forward()

    def forward(self) -> None:
        """Recompute positions and muscle forces for the current ``data`` state without stepping.

        For tests and tools that set ``data.qpos``/``data.act`` directly.
        """
        mujoco.mj_forward(self.model, self.data)
        self._update_muscles()
        mujoco.mj_forward(self.model, self.data)

    def step(self, duration: float | None = None) -> None:
        """Advance by ``duration`` simulated seconds (one physics step if None)."""
        n = 1 if duration is None else max(1, int(round(duration / self.model.opt.timestep)))
        m, d = self.model, self.data
        for _ in range(n):
            self.drift.advance(d.time)
            self._update_muscles()
            mujoco.mj_step(m, d)
        # mj_step leaves positions, tendon lengths and sensors at the state *before* its
        # integration; recompute them (the state itself is unchanged) so that what is
        # read or rendered now, and what :meth:`get_state` captures, is the current pose.
        mujoco.mj_forward(m, d)

    def settle(self, max_time: float = 10.0, tolerance: float = 1e-3) -> SettleResult:
        """Step until the gripper stops moving, at most ``max_time`` simulated seconds.

        "Stopped": the fast pressures are within 1 % of the valve range of their
        commands and the gripper's mean speed over two consecutive 50 ms windows
        is below ``tolerance`` (m/s).  The slow creep may still be relaxing.
        """
        window, start, calm = 0.05, self.data.time, 0
        pos = self.gripper_position()
        span = self.pressure_range[1] - self.pressure_range[0]
        while self.data.time - start < max_time - 1e-12:
            self.step(window)
            new = self.gripper_position()
            speed = np.linalg.norm(new - pos) / window
            pos = new
            lagging = np.max(np.abs(self.data.ctrl[self._fast_ids] - self.data.act[self._fast_act])) > 0.01 * span
            calm = calm + 1 if (speed < tolerance and not lagging) else 0
            if calm >= 2:
                return SettleResult(True, self.data.time - start)
        return SettleResult(False, self.data.time - start)

    # ------------------------------------------------------------ world state
    def get_state(self) -> dict[str, np.ndarray]:
        """The whole physical state, to continue this arm exactly (:meth:`set_state`).

        MuJoCo's integration state (time, ``qpos``, ``qvel``, ``act`` -- the valve lag
        and the creep --, controls, applied forces, the solver's warm start), the
        finger servo references, the actuator gains of the current step, the
        Maxwell-slip sliders (hysteresis), the external torques and the drift
        (gains, ageing rates, update schedule and its random generator).  Arrays
        only (the generator's state as a JSON string), so it fits an ``.npz``.
        """
        m, d = self.model, self.data
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        physics = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, physics, spec)
        return {"physics": physics, "qpos_spring": m.qpos_spring.copy(),
                "gain": m.actuator_gainprm[:, 0].copy(), "hysteresis": self.hysteresis.z.copy(),
                "external_torque": self._external_torque.copy(),
                "drift": np.array(json.dumps(self.drift.get_state()))}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Continue from a state of :meth:`get_state` taken on an arm of the same preset.

        The derived quantities (positions, tendon lengths) are recomputed from the
        state, as :meth:`step` leaves them, so a state captured after ``step`` or
        ``settle`` continues bit-identically.
        """
        m, d = self.model, self.data
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        physics = np.asarray(state["physics"], np.float64)
        if physics.shape != (mujoco.mj_stateSize(m, spec),):
            raise ConfigError("state.physics", f"has {physics.size} values; this arm's model needs "
                                               f"{mujoco.mj_stateSize(m, spec)} (another scene or preset?)")
        for key, target in (("qpos_spring", m.qpos_spring), ("gain", m.actuator_gainprm[:, 0]),
                            ("hysteresis", self.hysteresis.z), ("external_torque", self._external_torque)):
            if np.shape(state[key]) != target.shape:
                raise ConfigError(f"state.{key}", f"shape {np.shape(state[key])} does not fit this arm "
                                                  f"({target.shape})")
        mujoco.mj_setState(m, d, physics, spec)
        m.qpos_spring[:] = state["qpos_spring"]
        m.actuator_gainprm[:, 0] = state["gain"]
        self.hysteresis.z[:] = state["hysteresis"]
        self._external_torque[:] = state["external_torque"]
        self.drift.set_state(json.loads(str(state["drift"])))
        mujoco.mj_forward(m, d)

    # ---------------------------------------------------------------- gripper
    #: Finger servo references (m per finger, positive = opening; 0 = the 44 mm gap).
    GRIP_OPEN = 0.008    # 60 mm between the inner faces
    GRIP_CLOSED = -0.010  # 24 mm: squeezes a 40 mm object with ~5 N per finger

    def grip(self, opening: float) -> None:
        """Move both fingers' servo reference to ``opening`` (m per finger, + = open)."""
        if self._finger_joints is None:
            raise ConfigError("scene.mjcf", "the scene has no finger joints (finger_left, finger_right)")
        lo, hi = self.model.jnt_range[self._finger_joints[0]]
        self.model.qpos_spring[self._finger_qpos] = float(np.clip(opening, lo, hi))

    def open_gripper(self) -> None:
        """Fingers to :attr:`GRIP_OPEN`."""
        self.grip(self.GRIP_OPEN)

    def close_gripper(self) -> None:
        """Fingers to :attr:`GRIP_CLOSED` (they stop on an object between them)."""
        self.grip(self.GRIP_CLOSED)

    def finger_positions(self) -> np.ndarray:
        """The two fingers' slide positions (m, + = open), as their encoders report them."""
        if self._finger_joints is None:
            return np.zeros(0)
        return self.data.qpos[self._finger_qpos].copy()

    # ------------------------------------------------------------ observation
    @property
    def time(self) -> float:
        """Simulated time (s) since the last :meth:`reset`."""
        return float(self.data.time)

    def driven_encoder_angles(self) -> np.ndarray:
        """The driven DoFs' angles (rad) as their optical encoders report them, in
        :attr:`driven_joints` order."""
        return self._encode(self.data.qpos[self._qpos_adr[self._driven_idx]])

    def encoder_angles(self) -> np.ndarray:
        """All five DoFs' angles (rad) as their encoders report them, in
        :data:`cortexsim.robot.scene.DOF_NAMES` order (the fingers have their own,
        :meth:`finger_positions`)."""
        return self._encode(self.data.qpos[self._qpos_adr])

    joint_angles = _deprecated_alias("joint_angles", "driven_encoder_angles")
    all_joint_angles = _deprecated_alias("all_joint_angles", "encoder_angles")

    def _encode(self, q: np.ndarray) -> np.ndarray:
        if self._counts == 0:
            return np.array(q, dtype=float)
        step = 2.0 * math.pi / self._counts
        return np.round(np.asarray(q) / step) * step

    def muscle_pressures(self) -> np.ndarray:
        """Effective pressures ``(5, 2)`` (agonist, antagonist) in bar, all DoFs."""
        d = self.data
        p = self._share_fast * d.act[self._fast_act] + self._share_creep * d.act[self._creep_act]
        return p.reshape(len(DOF_NAMES), 2)

    def muscle_tensions(self) -> np.ndarray:
        """Tensions ``(5, 2)`` in newtons (>= 0: the actuators only pull)."""
        f = self.data.actuator_force
        return -(f[self._fast_ids] + f[self._creep_ids]).reshape(len(DOF_NAMES), 2)

    def muscle_lengths(self) -> np.ndarray:
        """Muscle lengths ``(5, 2)`` in metres."""
        return (self._muscles.L_zero + self.data.ten_length[self._tendon_ids]).reshape(len(DOF_NAMES), 2)

    def set_external_torque(self, name: str, torque: float) -> None:
        """Apply a constant external torque (N m) to DoF ``name`` (a load, a push)."""
        self._external_torque[DOF_NAMES.index(name)] = float(torque)

    def gripper_position(self) -> np.ndarray:
        """Ground-truth position (m) of the gripper's marker centre; for evaluation only."""
        return self.data.site_xpos[self._site].copy()

    @property
    def marker_radius(self) -> float:
        """Radius (m) of the red sphere on the gripper that the cameras track."""
        return float(self.model.geom_size[self._marker_geom, 0])

    @property
    def marker_geom_id(self) -> int:
        """MuJoCo geom id of the gripper's marker sphere (e.g. to test its visibility)."""
        return int(self._marker_geom)

    @property
    def gripper_threshold(self) -> RedThreshold:
        """The colour threshold (:class:`cortexsim.robot.vision.RedThreshold`) that finds the marker."""
        if self._threshold is None:
            from .vision import RedThreshold
            self._threshold = RedThreshold.from_preset(self.preset["vision"])
        return self._threshold

    @property
    def cameras(self) -> StereoCameras:
        """The stereo cameras (created on first use; needs working OpenGL)."""
        if self._cameras is None:
            from .cameras import StereoCameras
            c = self.preset["cameras"]
            self._cameras = StereoCameras(self.model, c["names"], c["width"], c["height"])
        return self._cameras

    def observe(self) -> dict[str, Any]:
        """What the controller sees: camera frames and the detected gripper pixels.

        Returns ``{"images": [rgb_left, rgb_right], "gripper_px": array([u1, v1, u2, v2]),
        "joint_angles": driven_encoder_angles()}``; ``u, v`` in the convention of
        :mod:`cortexsim.robot.cameras`, NaN where a camera does not see the gripper.
        """
        from .vision import jpeg_round_trip, locate_gripper
        cams = self.cameras
        quality = self.preset["cameras"]["jpeg_quality"]
        frames = [jpeg_round_trip(f, quality) for f in cams.render(self.data)]
        px = []
        for f in frames:
            det = locate_gripper(f, self.gripper_threshold)
            px += [det.u, det.v]
        return {"images": frames, "gripper_px": np.array(px), "joint_angles": self.driven_encoder_angles()}

    def close(self) -> None:
        """Release the cameras' rendering context (the arm stays usable without cameras)."""
        if self._cameras is not None:
            self._cameras.close()
            self._cameras = None
