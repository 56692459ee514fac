"""Visuo-motor control with a topology representing network and per-unit Jacobians.

Schulten & Zeller, eqs. [2]-[3] (Martinetz, Ritter & Schulten 1990; Hesselroth et al. 1994).
A neural gas of N units over the 4-D camera space of targets holds per unit
``s`` a pressure vector ``theta_s`` and a Jacobian ``A_s = d theta / d v``
(:class:`cortexsim.models.local_linear.LocalLinearMap`).  A movement to the
target ``u`` is the coarse move ``theta_0 = theta_s + A_s (u - w_s)`` followed by
the feedback iteration of eq. [3],

    theta_n = theta_{n-1} + A_s (u - v_{n-1}),   v_n = v(theta_n),

for a few corrective steps.  ``A_s`` of the corrections is by default the target's
(as published); ``correction_jacobian = "current"`` takes it from the units nearest the
gripper's observed position ``v_{n-1}`` instead, re-ranked every step (issue 16: near a
fold of the arm's inverse the target's units linearize another branch).
``correction_update = "secant"`` corrects that Jacobian within the movement from its own
displacements (Broyden 1965), ``A <- A + (dtheta - A dv) dv^T / |dv|^2``, so that a map that
learned the other branch of the fold (the wrist's sign flipped) stops steering the wrong way;
``correction_box`` solves each correction as the least-squares problem of the forward
Jacobian ``F = A^+`` inside the command box, ``min |F dtheta - (u - v)|``, so that a DoF at
its limit leaves the others to do what they can instead of being clipped away;
``correction_restarts = n``: a reach that stalled above 1 px starts again (up to n times)
from the coarse move ``theta_s + A_s (u - w_s)`` of a unit among the target's nearest whose
move lies elsewhere in command space -- where the map mixes the fold's two branches, a unit
of the other branch -- with that unit's Jacobian; the reach keeps its best command.
``correction_probes = n``: a series of corrections that ended farther than 1 px (near a fold a
Jacobian of the wrong branch steers a weak direction the wrong way, so the error creeps up
again after the first steps) measures the arm's forward Jacobian where it stalled, moving
each DoF in turn by ``probe_bar``, ``F e_j = dv_j / dtheta_j``, before any restart; a new
series follows with its damped least-squares inverse (Levenberg 1944; Wampler 1986),
``A = (F^T F + mu^2 I)^-1 F^T``, ``mu = PROBE_DAMPING sigma_max(F)``, each step at most
``PROBE_TRUST_BAR`` in any DoF, halved at every rise of the error, the series ended after
``MEASURED_MAX_RISES`` rises in a row; up to n times while the error stays above 1 px.  A step that
loses the gripper from view is followed by the best command seen, before the probes and restarts.
A learning trial makes the coarse move, one correction (plus exploratory noise, so
that the displacements span all directions while the Jacobians are still poor), and teaches the map the
observed pair ``(v_1, theta_1)`` and displacement ``(v_1 - v_0, theta_1 - theta_0)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from cortexsim.models.local_linear import LocalLinearMap
from cortexsim.schedules import ExponentialSchedule

from .base import Policy, Reach, ReachSteps, run_reach
from .plant import ArmPlant, Observation
from .settings import command_box

CAMERA_DIM = 4
# Corrective movements per learning trial; each displacement is one Jacobian update.
TRAINING_CORRECTIONS = 2
# Adaptive correction gain (``backtrack``): a correction that removed less than 30 % of
# the error raises the gain by 1.5 (up to MAX_GAIN); one that increased it halves it.
SLOW_PROGRESS = 0.7
MAX_GAIN = 4.0
MIN_GAIN = 0.125
RETURN_MARGIN_PX = 0.5  # a reach that ended this much worse than its best returns there
OVERSHOOT_PX = 0.0  # an increase above this counts as an overshoot
# Restarts: candidates among this many nearest units, at least this far (bar) from all tried.
RESTART_POOL = 12
RESTART_SEPARATION_BAR = 1.0
RESTART_ABOVE_PX = 1.0      # only a reach that ended farther than this restarts
# A secant update needs a displacement above the cameras' noise and the creep between moves.
SECANT_MIN_PX = 1.0
# Probes: only a series of corrections that ended farther than this measures the Jacobian; mu of
# the damped inverse, relative to F's largest singular value (a DoF at the fold moves the gripper
# little and its column is damped instead of inverted).
PROBE_ABOVE_PX = 1.0
PROBE_DAMPING = 0.1
PROBE_TRUST_BAR = 0.5       # largest change of any DoF in one step of a measured Jacobian
MEASURED_MAX_RISES = 2      # a measured series stops after this many rises of the error in a row


def damped_inverse(forward: np.ndarray, damping: float = PROBE_DAMPING) -> np.ndarray:
    """The damped least-squares inverse ``(F^T F + mu^2 I)^-1 F^T`` (M, D) of a forward Jacobian F (D, M).

    ``mu = damping * sigma_max(F)`` (Levenberg 1944; Wampler 1986): directions of F's singular
    values well above mu are inverted (``A F ~ I``), a direction near a fold (sigma -> 0) gets the
    step ``sigma / (sigma^2 + mu^2)`` instead of ``1 / sigma``.
    """
    forward = np.asarray(forward, np.float64)
    mu2 = (damping * np.linalg.norm(forward, 2)) ** 2
    m = forward.shape[1]
    return np.linalg.solve(forward.T @ forward + mu2 * np.eye(m), forward.T)


def probe_direction(theta: np.ndarray, step: np.ndarray, box: np.ndarray, size: float) -> np.ndarray:
    """Signed probe sizes per DoF: the way the map's step points, unless that leaves the box."""
    sign = np.where(step < 0, -1.0, 1.0)
    leaves = (theta + sign * size < box[:, 0]) | (theta + sign * size > box[:, 1])
    return np.where(leaves, -sign, sign) * size


def secant_update(jac: np.ndarray, dv: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
    """Broyden's rank-one update of an inverse Jacobian (M, D) from one displacement.

    ``A' = A + (dtheta - A dv) dv^T / (dv . dv)``: the least change of A (Frobenius norm)
    with ``A' dv = dtheta`` (Broyden 1965), so that a direction the movement has just
    tried is mapped as the arm really moved; directions orthogonal to ``dv`` keep A.
    """
    dv = np.asarray(dv, np.float64)
    return jac + np.outer(np.asarray(dtheta, np.float64) - jac @ dv, dv) / float(dv @ dv)


def box_constrained_step(jac: np.ndarray, error: np.ndarray, theta: np.ndarray, box: np.ndarray,
                         gain: float = 1.0) -> np.ndarray:
    """The correction ``d`` of eq. [3] as a least-squares problem inside the command box.

    ``min |F d - e|^2`` subject to ``lo <= theta + gain d <= hi``, with ``F = A^+`` the
    forward Jacobian (pixels per bar) of the inverse Jacobian ``A`` (M, D) and ``e = u - v``.
    Unconstrained its minimizer is ``F^+ e = A e`` (A of full row rank), eq. [3]'s step;
    when that would leave the box, the DoFs still free take over what the clipped one
    cannot do (SciPy's bounded linear least squares).
    """
    from scipy.optimize import lsq_linear
    step = jac @ error
    lo, hi = (box[:, 0] - theta) / gain, (box[:, 1] - theta) / gain
    if np.all(step >= lo) and np.all(step <= hi):
        return step
    forward = np.linalg.pinv(jac)
    # theta may lie just outside the box (a margin change, drift): keep the bounds ordered.
    lo, hi = np.minimum(lo, 0.0), np.maximum(hi, 0.0)
    return lsq_linear(forward, error, bounds=(lo, hi)).x


class TRNController(Policy):
    """Pressure differences from camera coordinates: neural gas + local Jacobians."""

    kind = "trn"

    def __init__(self, settings: dict[str, Any], n_outputs: int, pixel_bounds: np.ndarray,
                 pressure_box: np.ndarray, seed: int = 0):
        c = settings["controller"]
        self.settings = settings
        self.n_average = c["n_average"]
        self.map = LocalLinearMap(c["n_units"], CAMERA_DIM, n_outputs, lam=c["lam"], epsilon=c["epsilon"],
                                  cooperation=c["cooperation"], coop_range=c["coop_range"],
                                  theta_epsilon=c["theta_epsilon"], jacobian_epsilon=c["jacobian_epsilon"],
                                  n_steps=c["n_steps"], random_state=seed)
        # Shared slow correction of every unit's output (continued learning under drift).
        self.bias = np.zeros(n_outputs)
        self.explore = ExponentialSchedule.from_value(c["explore"], c["n_steps"], "controller.explore")
        rng = np.random.default_rng([seed, 3])
        lo, hi = np.asarray(pixel_bounds, np.float64)
        # Initial entries: prototypes scattered over the targets' pixel box, the
        # middle of the pressure box, no Jacobian (learned from exploration).
        self.map.initialize(rng.uniform(lo, hi, (c["n_units"], CAMERA_DIM)),
                            np.asarray(pressure_box, np.float64).mean(axis=1),
                            np.zeros((n_outputs, CAMERA_DIM)))

    # ------------------------------------------------------------- movement
    def reach(self, plant: ArmPlant, target_px: np.ndarray, target_position: np.ndarray | None = None,
              n_corrections: int | None = None, n_average: int | None = None, learn: bool = False) -> Reach:
        """Coarse move, then up to ``n_corrections`` steps of eq. [3] (the settings' values by default).

        ``learn``: continued learning -- the movement's displacements and its final
        (pressure, pixels) pair update the map as in :meth:`train_trial` (no noise added),
        with the fixed cooperation range ``continued_coop_range``: a drift shifts the
        whole map alike, and a unit learning alone would win too rarely to follow it.
        ``target_position`` is unused (the map sees only pixels).
        """
        return run_reach(self.reach_steps(target_px, n_corrections, n_average, learn), plant.move)

    def policy_steps(self, target_px: np.ndarray, start: Observation, info: Mapping[str, Any]) -> ReachSteps:
        """The reach loop for :meth:`act` (``policy_options``: ``n_corrections``, ``n_average``, ``learn``)."""
        return self.reach_steps(target_px, **self.policy_options)

    def reach_steps(self, target_px: np.ndarray, n_corrections: int | None = None, n_average: int | None = None,
                    learn: bool = False) -> ReachSteps:
        """:meth:`reach` as a generator of commands (:data:`~cortexsim.robot.controllers.base.ReachSteps`)."""
        c = self.settings["controller"]
        n_corr = c["n_corrections"] if n_corrections is None else n_corrections
        k = self.n_average if n_average is None else n_average
        backtrack = c.get("backtrack", False)
        u = np.asarray(target_px, np.float64)
        # Files saved before these settings existed lack them: today's behaviour.
        at_current = c.get("correction_jacobian", "target") == "current"
        k_corr = c.get("correction_average", 0) or k
        jac = self.map.local_jacobian(u, k_corr)
        coarse = self.map.predict(u[None, :], k)[0] + self.bias
        theta, obs = yield coarse
        if not obs.visible:
            # Lost by a camera (the linear extrapolation left the field of view): fall back
            # to the nearest units' stored pressures, without extrapolation.
            theta, obs = yield self.map.theta_[self.map.nearest(u, k)].mean(axis=0) + self.bias
        out = Reach()
        err = out.record(theta, obs, u)
        theta, obs, err = yield from self._corrections(u, theta, obs, err, jac, out, n_corr, k_corr, learn)
        restarts = c.get("correction_restarts", 0)
        if (c.get("correction_probes", 0) or restarts) and not obs.visible and np.isfinite(out.errors_px).any():
            # A step lost the gripper (a poorly trained unit's Jacobian threw it out of view):
            # go back to the best command seen, so that probes and restarts start from a seen arm.
            theta, obs, err = yield from self._back_to_best(u, out)
        for _ in range(c.get("correction_probes", 0)):
            if not obs.visible or err <= max(PROBE_ABOVE_PX, c["tolerance_px"]):
                break
            theta, obs, err = yield from self._probed_corrections(u, theta, obs, err, jac, out, n_corr, k_corr)
            if not obs.visible:
                theta, obs, err = yield from self._back_to_best(u, out)
        # (A gripper still out of view after the return to the best command restarts too.)
        restarted = bool(restarts) and not err <= max(RESTART_ABOVE_PX, c["tolerance_px"])
        if restarted:
            # Stalled: a fold of the arm's inverse (the units' branch cannot reach the target
            # inside the box, or their Jacobian steers the wrong way) -- start again from the
            # coarse move of a nearby unit that sits elsewhere in command space (another branch).
            for s in self.restart_units(u, out.commands, restarts):
                start = self.map.theta_[s] + self.map.jacobian_[s] @ (u - self.map.centers_[s]) + self.bias
                theta, obs = yield start
                err = out.record(theta, obs, u)
                if not obs.visible:
                    continue
                theta, obs, err = yield from self._corrections(u, theta, obs, err, self.map.jacobian_[s], out,
                                                               n_corr, k_corr, learn, first_from_map=False)
                if err <= c["tolerance_px"]:
                    break
        # With the current position's Jacobian (or a restart's) a step may come from a poorly trained
        # unit at the edge of the view and lose the gripper: then go back to the best command as well.
        probing = c.get("correction_probes", 0) > 0
        lost = (at_current or restarted or probing) and not np.isfinite(err) and bool(np.isfinite(out.errors_px).any())
        if backtrack and out.errors_px and (np.isfinite(err) or lost):
            best = int(np.nanargmin(out.errors_px))
            if lost or err > out.errors_px[best] + RETURN_MARGIN_PX:
                # Corrections made it worse: go back to the best command seen (hysteresis
                # makes the return approximate).
                theta, obs = yield out.commands[best]
                err = out.record(theta, obs, u)
        if learn:
            shared = c.get("shared_correction", 0.0)
            if shared > 0 and obs.visible and err <= c.get("shared_max_px", 2.0):
                # A drift moves the whole map alike: a slow shared offset follows it everywhere,
                # from the converged command's departure from the coarse prediction.
                self.bias += shared * (theta - coarse)
            self.map.learn(u, x0=obs.pixels if obs.visible else None, y0=theta - self.bias,
                           coop_range=c["continued_coop_range"], rate_floor=c.get("continued_rate_floor", 0.0))
        return out

    def _corrections(self, u: np.ndarray, theta: np.ndarray, obs: Observation, err: float, jac: np.ndarray,
                     out: Reach, n_corr: int, k_corr: int, learn: bool, first_from_map: bool = True,
                     measured: bool = False):
        """Up to ``n_corr`` steps of eq. [3] from ``(theta, obs)``, recorded in ``out``; returns the last
        (command, observation, error).  ``first_from_map=False``: ``jac`` (a restart unit's) is kept
        for the first step even with ``correction_jacobian = "current"``; ``measured``: ``jac`` was measured
        by probes (:meth:`_probed_corrections`) and drives every step, each at most ``PROBE_TRUST_BAR``."""
        c = self.settings["controller"]
        gain = c.get("correction_gain", 1.0)
        backtrack = c.get("backtrack", False)
        at_current = c.get("correction_jacobian", "target") == "current"
        secant = c.get("correction_update", "fixed") == "secant"
        box = command_box(self.settings) if c.get("correction_box", False) else None
        rising, trust = 0, PROBE_TRUST_BAR
        for step in range(n_corr):
            if not obs.visible or err <= c["tolerance_px"]:
                break
            if at_current and not measured and not (secant and step > 0) and (first_from_map or step > 0):
                # Near a fold of the arm's inverse the target's units linearize the wrong
                # branch; the units where the gripper now is linearize the one it is on.
                # (With secant updates only the first step's: later ones refine it.)
                jac = self.correction_jacobian(u, obs.pixels, k_corr)
            if measured:
                # A trust region: a probe's column can be off (creep, the hysteresis band), and
                # its damped inverse must not throw the arm across a fold on the strength of it.
                # The region halves at every rise of the error (the gain alone would not shorten a capped step).
                d = gain * (jac @ (u - obs.pixels))
                new_theta, new_obs = yield theta + d * min(1.0, trust / max(np.max(np.abs(d)), 1e-12))
            elif box is None:
                new_theta, new_obs = yield theta + gain * (jac @ (u - obs.pixels))
            else:
                new_theta, new_obs = yield theta + gain * box_constrained_step(jac, u - obs.pixels, theta, box, gain)
            prev_err, err = err, out.record(new_theta, new_obs, u)
            rising = rising + 1 if err > prev_err else 0
            trust *= 0.5 if rising else 1.0
            if measured and rising >= MEASURED_MAX_RISES:
                # The measured linearization no longer describes the arm here: stop, and let the
                # next probes measure again from the best command.
                theta, obs = new_theta, new_obs
                break
            if backtrack and err > prev_err + OVERSHOOT_PX:
                # The step overshot or went the wrong way (a poor local Jacobian): halve the gain.
                gain = max(0.5 * gain, MIN_GAIN)
            elif backtrack and err > SLOW_PROGRESS * prev_err:
                # Too timid (the Jacobian underestimates this direction): be bolder.
                gain = min(1.5 * gain, MAX_GAIN)
            if new_obs.visible:
                dv, dth = new_obs.pixels - obs.pixels, new_theta - theta
                if secant and np.linalg.norm(dv) >= SECANT_MIN_PX:
                    # dth is what was sent (clipped): the secant learns the arm, not the wish.
                    jac = secant_update(jac, dv, dth)
                if learn and c.get("continued_jacobians", True):
                    self.map.learn(u, dx=dv, dy=dth, adapt=False, advance=False,
                                   coop_range=c["continued_coop_range"],
                                   rate_floor=c.get("continued_rate_floor", 0.0))
            theta, obs = new_theta, new_obs
        return theta, obs, err

    def _back_to_best(self, u: np.ndarray, out: Reach):
        """Send the best command of ``out`` again; returns (command, observation, error)."""
        theta, obs = yield out.commands[int(np.nanargmin(out.errors_px))]
        return theta, obs, out.record(theta, obs, u)

    def _probed_corrections(self, u: np.ndarray, theta: np.ndarray, obs: Observation, err: float,
                            jac: np.ndarray, out: Reach, n_corr: int, k_corr: int):
        """Measure the forward Jacobian F by moving each DoF in turn by ``probe_bar`` (towards the map's
        step, inside the box; from the best command seen if the series drifted off it),
        ``F e_j = dv_j / dtheta_j``, then up to ``n_corr`` steps of eq. [3] with its damped inverse
        (:func:`damped_inverse`); returns the last (command, observation, error)."""
        c = self.settings["controller"]
        best = int(np.nanargmin(out.errors_px))
        if err > out.errors_px[best] + RETURN_MARGIN_PX:
            # The series drifted off after its best step: measure where the map had got closest.
            theta, obs = yield out.commands[best]
            err = out.record(theta, obs, u)
            if not obs.visible:
                return theta, obs, err
        forward = np.zeros((CAMERA_DIM, len(theta)))
        sizes = probe_direction(theta, jac @ (u - obs.pixels), command_box(self.settings), c.get("probe_bar", 0.3))
        for j in range(len(theta)):
            new_theta, new_obs = yield theta + np.eye(len(theta))[j] * sizes[j]
            err = out.record(new_theta, new_obs, u)
            if not new_obs.visible:
                return new_theta, new_obs, err
            moved = new_theta[j] - theta[j]      # what was sent (clipped), not the wish
            forward[:, j] = (new_obs.pixels - obs.pixels) / moved if moved else 0.0
            theta, obs = new_theta, new_obs
        return (yield from self._corrections(u, theta, obs, err, damped_inverse(forward), out, n_corr, k_corr,
                                             False, measured=True))

    def restart_units(self, target_px: np.ndarray, tried: list[np.ndarray], n: int) -> list[int]:
        """Up to ``n`` of the :data:`RESTART_POOL` units nearest the target whose coarse move to it lies
        farther than :data:`RESTART_SEPARATION_BAR` (any DoF) from every command tried and chosen."""
        u = np.asarray(target_px, np.float64)
        chosen, seen = [], [np.asarray(t, np.float64) for t in tried]
        for s in self.map.nearest(u, min(RESTART_POOL, self.map.n_units)):
            start = self.map.theta_[s] + self.map.jacobian_[s] @ (u - self.map.centers_[s]) + self.bias
            if all(np.max(np.abs(start - t)) > RESTART_SEPARATION_BAR for t in seen):
                chosen.append(int(s))
                seen.append(start)
                if len(chosen) == n:
                    break
        return chosen

    def correction_jacobian(self, target_px: np.ndarray, current_px: np.ndarray | None, k: int) -> np.ndarray:
        """The Jacobian of a correction step of eq. [3], (M, 4).

        ``correction_jacobian = "target"``: A = mean of A_s over the k units nearest the
        target u (Schulten & Zeller eq. [3]); ``"current"``: over the k units nearest the
        gripper's observed position v_{n-1} (re-ranked every step), the local linearization
        of the branch of the inverse the arm is on.
        """
        where = self.settings["controller"].get("correction_jacobian", "target")
        x = target_px if where == "target" or current_px is None else current_px
        return self.map.local_jacobian(np.asarray(x, np.float64), k)

    def train_trial(self, plant: ArmPlant, target_px: np.ndarray, rng: np.random.Generator) -> Reach:
        """Coarse move + exploratory corrections (eq. [3] plus noise), then Widrow-Hoff updates.

        Every displacement between consecutive movements teaches the Jacobians;
        the last (pressure, pixels) pair, the closest to the target, teaches
        theta.  All updates spill over to the winner's neighbours.
        """
        u = np.asarray(target_px, np.float64)
        t = self.map.t_
        sigma = float(self.explore.values(t, t + 1)[0])
        jac = self.map.local_jacobian(u)
        out = Reach()
        theta, obs = plant.move(self.map.predict(u[None, :])[0])
        out.record(theta, obs, u)
        for _ in range(TRAINING_CORRECTIONS):
            correction = jac @ (u - obs.pixels) if obs.visible else 0.0
            new_theta, new_obs = plant.move(theta + correction + rng.normal(0.0, sigma, theta.shape))
            out.record(new_theta, new_obs, u)
            if obs.visible and new_obs.visible:
                self.map.learn(u, dx=new_obs.pixels - obs.pixels, dy=new_theta - theta, adapt=False,
                               advance=False)
            theta, obs = new_theta, new_obs
        self.map.learn(u, x0=obs.pixels if obs.visible else None, y0=theta)
        return out

    # ---------------------------------------------------------- persistence
    def get_state(self) -> dict[str, np.ndarray]:
        """The map's arrays and the shared output bias."""
        state = {k: np.asarray(v) for k, v in self.map.get_state().items()}
        state["bias"] = self.bias.copy()
        return state

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Load the arrays of :meth:`get_state` (a state without ``bias`` gets a zero bias)."""
        state = dict(state)
        bias = state.pop("bias", None)      # files written before the shared correction have none
        self.map.set_state({k: (v if np.ndim(v) else v.item()) for k, v in state.items()})
        self.bias = np.zeros(self.map.out_dim) if bias is None else np.asarray(bias, np.float64).copy()

    @property
    def steps(self) -> int:
        """Learning steps taken."""
        return self.map.t_
