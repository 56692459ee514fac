"""The further 1-D output of a local linear map (Sarkar & Schulten 1995's gripper roll).

With ``aux_dim = E > 0`` each unit s of a :class:`~cortexsim.models.local_linear.LocalLinearMap`
holds a further output, a linear function of E extra features e that do not take
part in choosing the winner (e.g. the seen orientation of the object):

    r(x, e) = r_s + c_s . z_s,   z_s = (e, (x - w_s) / sigma_r),

(the offset term only with ``aux_offset_scale = sigma_r > 0``; it lets the output
vary across a unit's Voronoi cell), learned by the normalised Widrow-Hoff rule with
the cooperation weights h_k of the other outputs (and its own rate eps_r(t)), for an
observed pair (z0, r0):

    (r_k, c_k) <- (r_k, c_k) + eps_r(t) h_k (r0 - r_k - c_k . z0_k) (1, z0_k) / (1 + |z0_k|^2).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError


class AuxiliaryOutput:
    """Mixin of LocalLinearMap: the further output's inputs, prediction and learning step.

    Needs ``aux_dim``, ``aux_offset_scale``, ``aux_theta_`` (N,), ``aux_grad_`` (N, E [+ D]),
    ``nearest`` and the prototypes ``_centers`` of the map.
    """

    def _aux_features(self, features: np.ndarray) -> np.ndarray:
        if not self.aux_dim:
            raise ConfigError("aux_dim", "this map has no further output (aux_dim = 0)")
        e = np.asarray(features, np.float64)
        if e.shape != (self.aux_dim,):
            raise ConfigError("features", f"need {self.aux_dim} extra features, got shape {e.shape}")
        return e

    def _aux_inputs(self, idx: np.ndarray, x: np.ndarray, e: np.ndarray) -> np.ndarray:
        """z_k = (e, (x - w_k) / sigma_r) for the units idx, (K, E [+ D])."""
        z = np.broadcast_to(e, (len(idx), self.aux_dim))
        if self.aux_offset_scale > 0:
            z = np.concatenate([z, (np.asarray(x, np.float64) - self._centers[idx]) / self.aux_offset_scale],
                               axis=1)
        return z

    def predict_aux(self, x: np.ndarray, features: np.ndarray, n_average: int = 1) -> float:
        """The further output ``r_s + c_s . z_s`` of the winner for input x (or the mean over the
        ``n_average`` nearest units); ``features`` e do not take part in choosing them."""
        e = self._aux_features(features)
        idx = self.nearest(x, n_average)
        z = self._aux_inputs(idx, x, e)
        return float(np.mean(self.aux_theta_[idx] + np.einsum("ke,ke->k", self.aux_grad_[idx], z)))

    def _learn_aux(self, units: np.ndarray, h: np.ndarray, x: np.ndarray, features: np.ndarray, target: float,
                   eps: float) -> None:
        """The normalised Widrow-Hoff step of the module docstring for the units with weights h."""
        e0, r0 = self._aux_features(features), float(target)
        if not (np.all(np.isfinite(e0)) and np.isfinite(r0) and np.all(np.isfinite(x))):
            return
        z = self._aux_inputs(units, x, e0)                                   # (K, E [+ D])
        err = r0 - self.aux_theta_[units] - np.einsum("ke,ke->k", self.aux_grad_[units], z)
        step = eps * h * err / (1.0 + np.einsum("ke,ke->k", z, z))
        self.aux_theta_[units] += step
        self.aux_grad_[units] += step[:, None] * z
