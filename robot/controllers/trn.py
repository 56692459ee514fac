"""Visuo-motor control with a topology representing network and per-unit Jacobians.

Seed eqs. [2]-[3] (Martinetz, Ritter & Schulten 1990; Hesselroth et al. 1994).
A neural gas of N units over the 4-D camera space of targets holds per unit
``s`` a pressure vector ``theta_s`` and a Jacobian ``A_s = d theta / d v``
(:class:`cortexsim.models.local_linear.LocalLinearMap`).  A movement to the
target ``u`` is the coarse move ``theta_0 = theta_s + A_s (u - w_s)`` followed by
the feedback iteration of eq. [3],

    theta_n = theta_{n-1} + A_s (u - v_{n-1}),   v_n = v(theta_n),

for a few corrective steps.  A learning trial makes the coarse move, one
correction (plus exploratory noise, so that the displacements span all
directions while the Jacobians are still poor), and teaches the map the
observed pair ``(v_1, theta_1)`` and displacement ``(v_1 - v_0, theta_1 - theta_0)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cortexsim.models.local_linear import LocalLinearMap
from cortexsim.schedules import ExponentialSchedule

from .base import Reach
from .plant import ArmPlant

CAMERA_DIM = 4
# Corrective movements per learning trial; each displacement is one Jacobian update.
TRAINING_CORRECTIONS = 2


class TRNController:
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
        """
        c = self.settings["controller"]
        n_corr = c["n_corrections"] if n_corrections is None else n_corrections
        k = self.n_average if n_average is None else n_average
        u = np.asarray(target_px, np.float64)
        jac = self.map.local_jacobian(u, k)
        theta, obs = plant.move(self.map.predict(u, k))
        out = Reach()
        err = out.record(theta, obs, u)
        for _ in range(n_corr):
            if not obs.visible or err <= c["tolerance_px"]:
                break
            new_theta, new_obs = plant.move(theta + jac @ (u - obs.pixels))
            err = out.record(new_theta, new_obs, u)
            if learn and new_obs.visible:
                self.map.learn(u, dx=new_obs.pixels - obs.pixels, dy=new_theta - theta, adapt=False,
                               advance=False, coop_range=c["continued_coop_range"])
            theta, obs = new_theta, new_obs
        if learn:
            self.map.learn(u, x0=obs.pixels if obs.visible else None, y0=theta,
                           coop_range=c["continued_coop_range"])
        return out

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
        theta, obs = plant.move(self.map.predict(u))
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
        return {k: np.asarray(v) for k, v in self.map.get_state().items()}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        self.map.set_state({k: (v if np.ndim(v) else v.item()) for k, v in state.items()})

    @property
    def steps(self) -> int:
        return self.map.t_
