"""Persistence of a :class:`~cortexsim.models.local_linear.LocalLinearMap`: its state arrays, and the
deprecated 0.1 attribute names."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from ..errors import ConfigError
from .compat import renamed


class LocalLinearState:
    """Mixin of LocalLinearMap: :meth:`get_state` / :meth:`set_state` (exact restore) and the old names."""

    def get_state(self) -> dict[str, Any]:
        """Arrays and counters that restore this map exactly (see :meth:`set_state`)."""
        self._check_ready()
        gas = self.gas_.get_state()
        state = {"theta": self.theta_.copy(), "jacobian": self.jacobian_.copy(), "t": int(self.t_),
                 "gas_weights": gas["weights"], "gas_t": int(gas["t"]), "gas_seed": int(gas["seed"])}
        for key in ("edge_list", "edge_age"):  # a TRN's graph (edge_age: the older dense format)
            if key in gas:
                state["gas_" + key] = gas[key]
        if self.aux_dim:
            state["aux_theta"], state["aux_grad"] = self.aux_theta_.copy(), self.aux_grad_.copy()
        if self._single_output:
            state["single_output"] = True
        return state

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`get_state`'s output."""
        th = np.asarray(state["theta"], np.float64)
        jac = np.asarray(state["jacobian"], np.float64)
        if th.ndim != 2 or jac.ndim != 3:
            raise ConfigError("state", f"theta/jacobian must be (N, M) and (N, M, D), got {th.shape}/{jac.shape}")
        self._prepare(jac.shape[2], th.shape[1])
        if th.shape != (self.n_units, self.n_outputs_) or jac.shape[:2] != th.shape:
            raise ConfigError("state", f"theta/jacobian shapes {th.shape}/{jac.shape} do not fit "
                                       f"N={self.n_units}, M={self.n_outputs_}, D={self.n_features_in_}")
        gas = {"weights": np.asarray(state["gas_weights"]), "t": int(state["gas_t"]),
               "seed": int(state["gas_seed"]), "periods": np.zeros(self.n_features_in_)}
        for key in ("edge_list", "edge_age"):
            if "gas_" + key in state:
                gas[key] = np.asarray(state["gas_" + key])
        self.gas_ = self._new_gas("uniform")
        self.gas_.set_state(gas)
        if self.aux_dim:
            if "aux_theta" not in state or "aux_grad" not in state:
                raise ConfigError("state", f"this map has aux_dim={self.aux_dim} but the state has no "
                                           "aux_theta/aux_grad")
            r = np.asarray(state["aux_theta"], np.float64)
            c = np.asarray(state["aux_grad"], np.float64)
            if r.shape != (self.n_units,) or c.shape != (self.n_units, self._aux_width):
                raise ConfigError("state", f"aux shapes {r.shape}/{c.shape} do not fit N={self.n_units}, "
                                           f"E={self.aux_dim} (+D offsets if aux_offset_scale > 0)")
            self.aux_theta_, self.aux_grad_ = r.copy(), c.copy()
        self.theta_, self.jacobian_, self.t_ = th.copy(), jac.copy(), int(state["t"])
        self._single_output = bool(state.get("single_output", False))
        self._centers = self.gas_.cluster_centers_.astype(np.float64)

    # ----------------------------------------------- deprecated old names
    theta = renamed("theta_", "theta")
    jacobian = renamed("jacobian_", "jacobian")
    aux_theta = renamed("aux_theta_", "aux_theta")
    aux_grad = renamed("aux_grad_", "aux_grad")
    centers = renamed("centers_", "centers", writable=False)
    gas = renamed("gas_", "gas", writable=False)
    coop_schedule = renamed("coop_schedule_", "coop_schedule")
    theta_schedule = renamed("theta_schedule_", "theta_schedule")
    jacobian_schedule = renamed("jacobian_schedule_", "jacobian_schedule")
    aux_schedule = renamed("aux_schedule_", "aux_schedule")

    @property
    def params(self) -> dict[str, Any]:
        """Deprecated: the schedule parameters; use get_params()."""
        warnings.warn("params is deprecated and will be removed in the next release; use get_params()",
                      DeprecationWarning, stacklevel=2)
        keys = ("lam", "epsilon", "coop_range", "theta_epsilon", "jacobian_epsilon", "lifetime", "aux_epsilon")
        return {k: getattr(self, k) for k in keys}
