"""The elastic net on a 2-D sheet (Durbin & Willshaw 1987; Durbin & Mitchison 1990)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import ConfigError
from ..kernels.elastic_net import make_elastic_net_kernel
from ..validation import check_number, check_schedule
from .compat import renamed
from .sheet import SheetModel


class ElasticNet(SheetModel):
    """Online elastic net of an H x W sheet.

    Each step presents one stimulus v and moves every unit by

        dy_j = alpha(t) [ w_j (v - y_j) + beta K(t) (laplacian y)_j ],
        w_j  = exp(-|v - y_j|^2 / 2K^2) / sum_k exp(-|v - y_k|^2 / 2K^2),

    the stochastic gradient of the elastic-net energy (see
    :mod:`cortexsim.kernels.elastic_net`).  K is annealed exponentially from
    ``k_width[0]`` to ``k_width[1]`` (as eq. [10] anneals sigma).

    Parameters
    ----------
    k_width : the assignment width K, a number or (K_i, K_f), in input units.
    alpha : learning rate, a number or (alpha_i, alpha_f).
    beta : tension constant (>= 0), per stimulus; alpha*beta*K <= 1/4 keeps the
        explicit tension step stable.  While K is large the tension wins and the
        net contracts; it unfolds as K is annealed below the data's scale.
    Other parameters as :class:`cortexsim.SOM`.

    Attributes
    ----------
    weights_, labels_, t_, seed_, n_features_in_ : as :class:`cortexsim.SOM`.
    k_schedule_, alpha_schedule_ : K(t) and alpha(t).
    """

    _kind = "elastic_net"
    _has_dual_mode = True  # kernel_mode="dual": two CPU threads (cortexsim.kernels.elastic_net_two_core)

    def __init__(self, shape: Sequence[int] = (32, 32), dim: int | None = None,
                 topology: str = "torus", periods: Sequence[float | None] | None = None,
                 k_width: float | Sequence[float] = (2.0, 0.5),
                 alpha: float | Sequence[float] = (0.5, 0.05), beta: float = 0.2,
                 n_steps: int = 100_000, init: str | np.ndarray = "random", random_state: int | None = None,
                 arch: str | None = None, kernel_mode: str = "auto", chunk_size: int = 65_536):
        super().__init__(shape=shape, dim=dim, topology=topology, periods=periods, n_steps=n_steps,
                         init=init, random_state=random_state, arch=arch, kernel_mode=kernel_mode,
                         chunk_size=chunk_size)
        self.k_width = k_width
        self.alpha = alpha
        self.beta = beta

    def _validate_params(self) -> None:
        super()._validate_params()
        beta = check_number(self.beta, "beta", 0.0)
        self.k_schedule_ = check_schedule(self.k_width, "k_width", self.n_steps)
        self.alpha_schedule_ = check_schedule(self.alpha, "alpha", self.n_steps, high=1.0)
        worst = max(self.alpha_schedule_.initial * beta * self.k_schedule_.initial,
                    self.alpha_schedule_.final * beta * self.k_schedule_.final)
        if worst > 0.25:
            # the explicit Laplacian step diverges (checkerboard blow-up) past 1/4
            raise ConfigError("beta", f"alpha*beta*K must stay <= 0.25 for a stable tension step, got {worst:.3g}")

    k_schedule = renamed("k_schedule_", "k_schedule")
    alpha_schedule = renamed("alpha_schedule_", "alpha_schedule")

    def _build_kernel(self) -> None:
        self._kernel = make_elastic_net_kernel(self.shape[0], self.shape[1], self.n_features_in_,
                                               self._periods, self.torus, self._mode)

    def _present(self, x: np.ndarray, t0: int) -> None:
        import taichi as ti

        n = x.shape[0]
        xs = ti.ndarray(ti.f32, shape=x.shape)
        xs.from_numpy(np.ascontiguousarray(x, np.float32))
        k_nd = ti.ndarray(ti.f32, shape=(n,))
        k_nd.from_numpy(self.k_schedule_.values(t0, t0 + n))
        a_nd = ti.ndarray(ti.f32, shape=(n,))
        a_nd.from_numpy(self.alpha_schedule_.values(t0, t0 + n))
        self._kernel.train(self._w, xs, k_nd, a_nd, float(self.beta), 0, n)
