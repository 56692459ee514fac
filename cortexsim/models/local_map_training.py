"""Training runs of local linear maps: schedules to per-step arrays, then the Taichi kernel or numpy.

One run presents the rows (x_t, y_t), t = t0, t0 + 1, ..., to the rule of
:mod:`cortexsim.kernels.local_linear` (Martinetz, Berkovich & Schulten 1993;
its numpy twin :func:`cortexsim.models.local_maps.local_map_step`), with the
annealed lambda_c(t), eps_theta(t), eps_A(t), lambda(t), eps(t) of exponential
schedules (the form of Schulten & Zeller eqs. [8], [10]).  The Taichi engine
runs in float32, the numpy engine (the reference, and the peer of
``benchmarks/bench_regressor.py``) in float64.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..backend import ensure_init
from ..kernels.select import ranks_needed
from ..schedules import ExponentialSchedule
from .local_maps import local_map_step

ENGINES = ("taichi", "numpy")


@dataclass(frozen=True)
class LocalMapSchedules:
    """The annealed parameters of one training run; ``epsilon = None``: the prototypes stay fixed."""

    coop_range: ExponentialSchedule
    theta_epsilon: ExponentialSchedule
    jacobian_epsilon: ExponentialSchedule
    lam: ExponentialSchedule
    epsilon: ExponentialSchedule | None
    normalise: bool = True
    delta: float = 0.0
    tol: float = 1e-4

    def step_arrays(self, t0: int, n: int, n_units: int, t0_gas: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The kernel's (n, 6) float32 schedule and (n, 2) int32 rank counts for steps t0 ... t0 + n - 1
        (the neural gas's lambda and eps at its own steps t0_gas ..., if they differ)."""
        tg = t0 if t0_gas is None else t0_gas
        coop = self.coop_range.values(t0, t0 + n)
        lam = self.lam.values(tg, tg + n)
        pf = np.zeros((n, 6), np.float32)
        pf[:, 0] = 1.0 / coop
        pf[:, 1] = self.theta_epsilon.values(t0, t0 + n)
        pf[:, 2] = self.jacobian_epsilon.values(t0, t0 + n)
        pf[:, 3] = 1.0 / lam
        pf[:, 5] = self.delta
        pi = np.zeros((n, 2), np.int32)
        # the cooperation's cut-off H_CUTOFF is the rank cut-off of select.ranks_needed at tol = 1e-4
        k_coop = ranks_needed(coop, 1e-4, n_units)
        if self.epsilon is not None:
            pf[:, 4] = self.epsilon.values(tg, tg + n)
            pi[:, 1] = ranks_needed(lam, self.tol, n_units)
        pi[:, 0] = np.maximum(k_coop, pi[:, 1])
        return pf, pi


def train_local_maps(w: np.ndarray, theta: np.ndarray, jac: np.ndarray, x: np.ndarray, y: np.ndarray,
                     schedules: LocalMapSchedules, t0: int = 0, engine: str = "taichi",
                     arch: str | None = None, chunk_size: int = 65_536, t0_gas: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Train on the rows of (x, y) as steps t0, t0 + 1, ...; returns the new (w, theta, jac).

    ``engine="taichi"``: the serial kernel of :mod:`cortexsim.kernels.local_linear`, chunks of
    ``chunk_size`` steps, float32; ``"numpy"``: :func:`local_map_step` row by row, float64.
    ``t0_gas``: the neural gas's own step count, when it differs from t0.
    """
    tg = t0 if t0_gas is None else t0_gas
    n_units = w.shape[0]
    if engine == "numpy":
        w, theta, jac = (np.array(a, np.float64) for a in (w, theta, jac))
        pf, pi = schedules.step_arrays(t0, x.shape[0], n_units, tg)
        for t in range(x.shape[0]):
            local_map_step(w, theta, jac, x[t], y[t], 1.0 / pf[t, 0], float(pf[t, 1]), float(pf[t, 2]),
                           1.0 / pf[t, 3], float(pf[t, 4]), int(pi[t, 1]), schedules.normalise, schedules.delta)
        return w, theta, jac
    import taichi as ti

    from ..kernels.local_linear import make_local_linear_kernel

    ensure_init(arch)
    kernel = make_local_linear_kernel(n_units, w.shape[1], theta.shape[1], schedules.normalise)
    arrays = []
    for a in (w, theta, jac):
        nd = ti.ndarray(ti.f32, shape=a.shape)
        nd.from_numpy(np.ascontiguousarray(a, np.float32))
        arrays.append(nd)
    for start in range(0, x.shape[0], chunk_size):
        stop = min(start + chunk_size, x.shape[0])
        pf, pi = schedules.step_arrays(t0 + start, stop - start, n_units, tg + start)
        nds = []
        for a, dtype in ((x[start:stop], ti.f32), (y[start:stop], ti.f32), (pf, ti.f32), (pi, ti.i32)):
            nd = ti.ndarray(dtype, shape=a.shape)
            nd.from_numpy(np.ascontiguousarray(a, np.float32 if dtype == ti.f32 else np.int32))
            nds.append(nd)
        kernel.train(*arrays, *nds, 0, stop - start)
    return tuple(a.to_numpy() for a in arrays)
