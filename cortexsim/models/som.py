"""The Kohonen self-organising map on a 2-D sheet (Schulten & Zeller eqs. [7]-[10])."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import ConfigError
from ..kernels.som import make_som_kernel
from ..validation import check_number, check_optional_int, check_schedule
from .compat import renamed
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
    init : ``"random"`` (uniform over the data's range), ``"retinotopic"``, or the initial
        weights as an (H * W, D) or (H, W, D) array.
    random_state : seed (int) for the initial weights and the stimulus stream.
    arch : Taichi backend (``auto``, ``cpu``, ``cuda``, ``vulkan``, ``metal``).
    kernel_mode : ``auto``, ``serial`` or ``parallel`` (see cortexsim.kernels).
    n_match : only the first n_match input dimensions choose the winner; the
        remaining ones are *outputs* attached to each unit (e.g. the motor
        vector V_j of Schulten & Zeller eq. [6]) that eq. [7] moves towards the presented
        values without their taking part in the match.  None: all dimensions.

    Attributes
    ----------
    weights_ : (H, W, D) float32, the prototypes w_j.
    labels_ : winner of each training row (after :meth:`fit` on an array).
    sigma_schedule_, epsilon_schedule_ : sigma(t) and eps(t) (eqs. [10], [8]).
    t_ : online steps done.  seed_ : the random seed used.  n_features_in_ : D.
    """

    _kind = "som"

    def __init__(self, shape: Sequence[int] = (32, 32), dim: int | None = None,
                 topology: str = "torus", periods: Sequence[float | None] | None = None,
                 sigma: float | Sequence[float] = (8.0, 1.0),
                 epsilon: float | Sequence[float] = (0.5, 0.01), n_steps: int = 100_000,
                 truncate: float = 4.0, init: str | np.ndarray = "random", random_state: int | None = None,
                 arch: str | None = None, kernel_mode: str = "auto", chunk_size: int = 65_536,
                 n_match: int | None = None):
        super().__init__(shape=shape, dim=dim, topology=topology, periods=periods, n_steps=n_steps,
                         init=init, random_state=random_state, arch=arch, kernel_mode=kernel_mode,
                         chunk_size=chunk_size)
        self.sigma = sigma
        self.epsilon = epsilon
        self.truncate = truncate
        self.n_match = n_match

    def _validate_params(self) -> None:
        super()._validate_params()
        check_optional_int(self.n_match, "n_match")
        check_number(self.truncate, "truncate", 0.0, low_open=True)
        self.sigma_schedule_ = check_schedule(self.sigma, "sigma", self.n_steps)
        self.epsilon_schedule_ = check_schedule(self.epsilon, "epsilon", self.n_steps, high=1.0)

    sigma_schedule = renamed("sigma_schedule_", "sigma_schedule")
    epsilon_schedule = renamed("epsilon_schedule_", "epsilon_schedule")

    def _matched_dims(self) -> int:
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
        sig = self.sigma_schedule_.values(t0, t0 + n)
        eps = self.epsilon_schedule_.values(t0, t0 + n)
        xs = ti.ndarray(ti.f32, shape=x.shape)
        xs.from_numpy(np.ascontiguousarray(x, np.float32))
        s_nd = ti.ndarray(ti.f32, shape=(n,))
        s_nd.from_numpy(sig)
        e_nd = ti.ndarray(ti.f32, shape=(n,))
        e_nd.from_numpy(eps)
        win = ti.ndarray(ti.i32, shape=(n,))
        self._kernel.train(self._w, xs, s_nd, e_nd, win, 0, n)
        self.last_winners_ = win.to_numpy()
