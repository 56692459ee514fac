"""The Kohonen self-organising map on a 2-D sheet (seed eqs. [7]-[10])."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import ConfigError
from ..kernels.som import make_som_kernel
from ..schedules import ExponentialSchedule
from .sheet import SheetModel


class SOM(SheetModel):
    """Online Kohonen map of an H x W sheet.

    Each step presents one stimulus v, finds the winner s = argmin ||v - w_j||
    and moves every unit by eq. [7], w_j += eps(t) h_js (v - w_j), with the
    Gaussian neighbourhood h_js of eq. [9] on the sheet (a torus by default)
    and the exponential schedules of eqs. [8] and [10].

    Parameters
    ----------
    shape : (H, W) of the sheet.
    dim : input dimension D (inferred from the data when None).
    topology : ``"torus"`` (periodic sheet) or ``"plane"`` (open edges).
    periods : per input dimension, its period or None; periodic dimensions use
        the shortest way round for distances and updates.  Taken from the
        stimulus source when None.
    sigma : neighbourhood width, a number (constant) or (sigma_i, sigma_f), in lattice units.
    epsilon : learning rate, a number or (eps_i, eps_f).
    n_steps : t_max, the number of online steps of :meth:`fit`.
    truncate : units farther than truncate*sigma from the winner are not updated
        (largest neglected h: exp(-truncate^2/2), 3.4e-4 for the default 4).
    init : ``"random"`` (uniform over the data's range) or ``"retinotopic"``.
    random_state : seed (int) for the initial weights and the stimulus stream.
    arch : Taichi backend (``auto``, ``cpu``, ``cuda``, ``vulkan``, ``metal``).
    kernel_mode : ``auto``, ``serial`` or ``parallel`` (see cortexsim.kernels).
    n_match : only the first n_match input dimensions choose the winner; the
        remaining ones are *outputs* attached to each unit (e.g. the motor
        vector V_j of seed eq. [6]) that eq. [7] moves towards the presented
        values without their taking part in the match.  None: all dimensions.
    """

    _kind = "som"

    def __init__(self, shape: Sequence[int] = (32, 32), dim: int | None = None,
                 topology: str = "torus", periods: Sequence[float | None] | None = None,
                 sigma: float | Sequence[float] = (8.0, 1.0),
                 epsilon: float | Sequence[float] = (0.5, 0.01), n_steps: int = 100_000,
                 truncate: float = 4.0, init: str = "random", random_state: int | None = None,
                 arch: str | None = None, kernel_mode: str = "auto", chunk_size: int = 65_536,
                 n_match: int | None = None):
        super().__init__(shape, dim, topology, periods, n_steps, init, random_state, arch,
                         kernel_mode, chunk_size)
        if n_match is not None and not (isinstance(n_match, int) and n_match >= 1):
            raise ConfigError("n_match", f"must be None or an integer >= 1, got {n_match!r}")
        self.n_match = n_match
        self.sigma = sigma
        self.epsilon = epsilon
        self.truncate = truncate
        self.sigma_schedule = ExponentialSchedule.from_value(sigma, n_steps, "sigma")
        self.epsilon_schedule = ExponentialSchedule.from_value(epsilon, n_steps, "epsilon")
        if self.epsilon_schedule.initial > 1 or self.epsilon_schedule.final > 1:
            raise ConfigError("epsilon", f"learning rates must be in (0, 1], got {epsilon!r}")
        if not (isinstance(truncate, (int, float)) and np.isfinite(truncate) and truncate > 0):
            raise ConfigError("truncate", f"must be a number > 0, got {truncate!r}")

    @property
    def n_match_(self) -> int:
        return self.n_features_in_ if self.n_match is None else self.n_match

    def _build_kernel(self) -> None:
        if self.n_match is not None and self.n_match > self.n_features_in_:
            raise ConfigError("n_match", f"must be at most the input dimension {self.n_features_in_}, got {self.n_match}")
        self._kernel = make_som_kernel(self.shape[0], self.shape[1], self.n_features_in_,
                                       self._periods, self.torus, self._mode, float(self.truncate),
                                       n_match=self.n_match)

    def _present(self, x: np.ndarray, t0: int) -> None:
        import taichi as ti

        n = x.shape[0]
        sig = self.sigma_schedule.values(t0, t0 + n)
        eps = self.epsilon_schedule.values(t0, t0 + n)
        xs = ti.ndarray(ti.f32, shape=x.shape)
        xs.from_numpy(np.ascontiguousarray(x, np.float32))
        s_nd = ti.ndarray(ti.f32, shape=(n,))
        s_nd.from_numpy(sig)
        e_nd = ti.ndarray(ti.f32, shape=(n,))
        e_nd.from_numpy(eps)
        win = ti.ndarray(ti.i32, shape=(n,))
        self._kernel.train(self._w, xs, s_nd, e_nd, win, 0, n)
        self.last_winners_ = win.to_numpy()
