"""Local linear maps on a neural gas (Martinetz, Ritter & Schulten 1990).

Each unit ``s`` of a neural gas over the input space holds, besides its
prototype ``w_s``, an output vector ``theta_s`` and a Jacobian
``A_s = d theta / d x``, so that near ``w_s`` the map is linear (seed eqs. [2],
[3]):

    y(x) ~= theta_s + A_s (x - w_s).

The prototypes follow the neural gas rule (:class:`cortexsim.models.neural_gas.NeuralGas`,
the seed's Voronoi cells); the outputs learn by error correction from
observations, with *cooperation*: the correction of the winner spills over to
other units with weight ``h_k = exp(-d_k / lambda_c(t))``, ``d_k`` the unit's
rank (neural gas) or its distance in the competitive-Hebbian graph, and
``lambda_c`` shrinking so that at the end units learn alone (seed,
"Topology Representing Network Algorithm for Visuo-Motor Control"):

    theta_k <- theta_k + eps_theta(t) h_k (y0 - theta_k - A_k (x0 - w_k))          (Widrow-Hoff)
    A_k     <- A_k + eps_A(t) h_k (dy - A_k dx) dx^T / |dx|^2                       (Widrow-Hoff)

for an observed pair ``(x0, y0)`` (output ``y0`` produced input ``x0``) and an
observed displacement ``(dx, dy)``.  With exact displacements of a linear
plant ``x = B y + c`` the second rule converges to ``B^{-1}``.

Optionally (``aux_dim = E > 0``) each unit holds a further 1-D output, e.g. the
gripper roll for grasping (Sarkar & Schulten 1995), a linear function of ``E``
extra features ``e`` that do not take part in choosing the winner (e.g. the seen
orientation of the object):

    r(x, e) = r_s + c_s . z_s,   z_s = (e, (x - w_s) / sigma_r),

(the offset term only with ``aux_offset_scale = sigma_r > 0``; it lets the output
vary across a unit's Voronoi cell), learned by the normalised Widrow-Hoff rule with
the same cooperation weights ``h_k`` as the other outputs (and its own rate
``eps_r(t)``), for an observed pair (z0, r0):

    (r_k, c_k) <- (r_k, c_k) + eps_r(t) h_k (r0 - r_k - c_k . z0_k) (1, z0_k) / (1 + |z0_k|^2).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..errors import ConfigError
from ..schedules import ExponentialSchedule
from .neural_gas import NeuralGas
from .trn import TopologyRepresentingNetwork

COOPERATION = ("rank", "graph", "none")

# Weights below this are treated as zero: the update is skipped for those units.
_H_CUTOFF = 1e-4


class LocalLinearMap:
    """Neural gas prototypes with per-unit output vectors and Jacobians.

    Parameters
    ----------
    n_units : N (the seed's controller uses 200).
    in_dim, out_dim : D (input, e.g. the 4 camera coordinates) and M (output, e.g. pressures).
    lam, epsilon : the neural gas's rank decay and learning rate for the prototypes
        (numbers or (initial, final) pairs, annealed over ``n_steps``).
    cooperation : ``"rank"`` (neighbours by neural-gas rank), ``"graph"`` (by hops in
        the competitive-Hebbian graph of a topology representing network) or
        ``"none"`` (only the winner learns).
    coop_range : lambda_c, the cooperation range in ranks or hops, (initial, final).
    theta_epsilon, jacobian_epsilon : eps_theta and eps_A of the Widrow-Hoff rules.
    n_steps : t_max of all schedules (learning steps); past it the final values hold.
    lifetime : edge lifetime of the graph (``cooperation="graph"`` only).
    aux_dim : E, the number of extra features of the further 1-D output per unit
        (0: no such output).
    aux_epsilon : eps_r, its learning rate (number or (initial, final) pair).
    aux_offset_scale : sigma_r > 0 adds the input offset (x - w_s) / sigma_r to the further
        output's inputs (0: the further output depends on x only through the winner).
    random_state, arch : seed and Taichi backend of the neural gas.
    """

    def __init__(self, n_units: int = 200, in_dim: int = 4, out_dim: int = 3,
                 lam: float | Sequence[float] = (10.0, 0.5),
                 epsilon: float | Sequence[float] = (0.3, 0.02),
                 cooperation: str = "rank",
                 coop_range: float | Sequence[float] = (10.0, 0.1),
                 theta_epsilon: float | Sequence[float] = (0.8, 0.3),
                 jacobian_epsilon: float | Sequence[float] = (0.8, 0.3),
                 n_steps: int = 1000, lifetime: float | Sequence[float] = (20.0, 100.0),
                 random_state: int | None = 0, arch: str | None = None, aux_dim: int = 0,
                 aux_epsilon: float | Sequence[float] = (0.5, 0.05), aux_offset_scale: float = 0.0):
        if cooperation not in COOPERATION:
            raise ConfigError("cooperation", f"must be one of {', '.join(COOPERATION)}, got {cooperation!r}")
        for name, v in (("n_units", n_units), ("in_dim", in_dim), ("out_dim", out_dim), ("n_steps", n_steps)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ConfigError(name, f"must be an integer >= 1, got {v!r}")
        if isinstance(aux_dim, bool) or not isinstance(aux_dim, (int, np.integer)) or aux_dim < 0:
            raise ConfigError("aux_dim", f"must be an integer >= 0, got {aux_dim!r}")
        self.n_units, self.in_dim, self.out_dim = int(n_units), int(in_dim), int(out_dim)
        self.aux_dim = int(aux_dim)
        if not (isinstance(aux_offset_scale, (int, float)) and np.isfinite(aux_offset_scale)
                and aux_offset_scale >= 0):
            raise ConfigError("aux_offset_scale", f"must be a number >= 0, got {aux_offset_scale!r}")
        self.aux_offset_scale = float(aux_offset_scale)
        # Inputs of the further output: the E features, then (if sigma_r > 0) the D offsets.
        self._aux_width = self.aux_dim + (self.in_dim if self.aux_offset_scale > 0 else 0)
        self.cooperation = cooperation
        self.n_steps = int(n_steps)
        self.random_state = random_state
        self.params = {"lam": lam, "epsilon": epsilon, "coop_range": coop_range,
                       "theta_epsilon": theta_epsilon, "jacobian_epsilon": jacobian_epsilon,
                       "lifetime": lifetime, "aux_epsilon": aux_epsilon}
        self.coop_schedule = ExponentialSchedule.from_value(coop_range, n_steps, "coop_range")
        self.theta_schedule = ExponentialSchedule.from_value(theta_epsilon, n_steps, "theta_epsilon")
        self.jacobian_schedule = ExponentialSchedule.from_value(jacobian_epsilon, n_steps, "jacobian_epsilon")
        self.aux_schedule = ExponentialSchedule.from_value(aux_epsilon, n_steps, "aux_epsilon")
        for s, name in ((self.theta_schedule, "theta_epsilon"), (self.jacobian_schedule, "jacobian_epsilon"),
                        (self.aux_schedule, "aux_epsilon")):
            if max(s.initial, s.final) > 1:
                raise ConfigError(name, f"learning rates must be in (0, 1], got {self.params[name]!r}")
        if cooperation == "graph":
            self.gas: NeuralGas = TopologyRepresentingNetwork(n_units, in_dim, lam=lam, epsilon=epsilon,
                                                             lifetime=lifetime, n_steps=n_steps,
                                                             random_state=random_state, arch=arch)
        else:
            self.gas = NeuralGas(n_units, in_dim, lam=lam, epsilon=epsilon, n_steps=n_steps,
                                 random_state=random_state, arch=arch)
        self.theta: np.ndarray | None = None      # (N, M)
        self.jacobian: np.ndarray | None = None   # (N, M, D)
        self.aux_theta: np.ndarray | None = None  # (N,)   r_s  (aux_dim > 0 only)
        self.aux_grad: np.ndarray | None = None   # (N, E [+ D]) c_s
        self.t_ = 0

    # ------------------------------------------------------------------ setup
    def initialize(self, centers: np.ndarray, theta: np.ndarray, jacobian: np.ndarray,
                   aux: float | np.ndarray = 0.0) -> "LocalLinearMap":
        """Set the initial entries: prototypes (N, D), outputs (N, M) or (M,), Jacobians (N, M, D) or
        (M, D), and (``aux_dim > 0``) the further output r_s, (N,) or a number (its gradients c_s start at 0)."""
        c = np.asarray(centers, np.float64)
        if c.shape != (self.n_units, self.in_dim):
            raise ConfigError("centers", f"must have shape {(self.n_units, self.in_dim)}, got {c.shape}")
        th = np.broadcast_to(np.asarray(theta, np.float64), (self.n_units, self.out_dim)).copy()
        jac = np.broadcast_to(np.asarray(jacobian, np.float64),
                              (self.n_units, self.out_dim, self.in_dim)).copy()
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(th)) and np.all(np.isfinite(jac))):
            raise ConfigError("initialize", "initial entries must be finite")
        seed = 0 if self.random_state is None else int(self.random_state)
        self.gas.set_state({"weights": c, "t": 0, "seed": seed, "periods": np.zeros(self.in_dim)})
        self.theta, self.jacobian, self.t_ = th, jac, 0
        if self.aux_dim:
            r = np.broadcast_to(np.asarray(aux, np.float64), (self.n_units,)).copy()
            if not np.all(np.isfinite(r)):
                raise ConfigError("initialize", "initial entries must be finite")
            self.aux_theta, self.aux_grad = r, np.zeros((self.n_units, self._aux_width))
        self._centers = self.gas.cluster_centers_.astype(np.float64)
        return self

    def _check_ready(self) -> None:
        if self.theta is None:
            raise RuntimeError("call initialize() (or set_state()) before using the LocalLinearMap")

    @property
    def centers(self) -> np.ndarray:
        """The prototypes w_s, (N, D) (a copy)."""
        self._check_ready()
        return self._centers.copy()

    # ---------------------------------------------------------------- queries
    def nearest(self, x: np.ndarray, k: int = 1) -> np.ndarray:
        """Indices of the k units nearest to x, nearest first."""
        self._check_ready()
        d = np.sum((self._centers - np.asarray(x, np.float64)) ** 2, axis=1)
        if k == 1:
            return np.array([int(np.argmin(d))])
        idx = np.argpartition(d, k - 1)[:k]
        return idx[np.argsort(d[idx])]

    def predict(self, x: np.ndarray, n_average: int = 1) -> np.ndarray:
        """``theta_s + A_s (x - w_s)`` of the winner, or the mean over the ``n_average``
        nearest units' linear predictions (the seed's averaging of the motor response)."""
        idx = self.nearest(x, n_average)
        x = np.asarray(x, np.float64)
        local = self.theta[idx] + np.einsum("kmd,kd->km", self.jacobian[idx], x - self._centers[idx])
        return local.mean(axis=0)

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
        return float(np.mean(self.aux_theta[idx] + np.einsum("ke,ke->k", self.aux_grad[idx], z)))

    def local_jacobian(self, x: np.ndarray, n_average: int = 1) -> np.ndarray:
        """``A_s`` of the winner (or the mean over the ``n_average`` nearest), (M, D)."""
        return self.jacobian[self.nearest(x, n_average)].mean(axis=0)

    def neighbourhood(self, x: np.ndarray, coop_range: float) -> np.ndarray:
        """Cooperation weights h_k for stimulus x: exp(-rank/lambda_c) or exp(-hops/lambda_c)."""
        self._check_ready()
        d = np.sum((self._centers - np.asarray(x, np.float64)) ** 2, axis=1)
        order = np.argsort(d, kind="stable")
        if self.cooperation == "none":
            h = np.zeros(self.n_units)
            h[order[0]] = 1.0
            return h
        if self.cooperation == "rank":
            dist = np.empty(self.n_units)
            dist[order] = np.arange(self.n_units)
        else:
            dist = self._graph_hops(int(order[0]))
        h = np.exp(-dist / coop_range)
        h[h < _H_CUTOFF] = 0.0
        return h

    def _graph_hops(self, source: int) -> np.ndarray:
        from scipy.sparse.csgraph import shortest_path

        graph = self.gas.to_sparse(weighted=False)
        # Units not connected to the winner are infinitely far: they do not learn.
        return shortest_path(graph, directed=False, unweighted=True, indices=source)

    # --------------------------------------------------------------- learning
    def adapt_prototypes(self, x: np.ndarray) -> None:
        """One neural gas step towards the input x (the target of a trial).

        Each unit's output is shifted by ``A_k dw_k`` as its prototype moves by
        ``dw_k``, so that the local linear map it represents stays where it was.
        """
        self._check_ready()
        self.gas.partial_fit(np.asarray(x, np.float32)[None, :])
        new = self.gas.cluster_centers_.astype(np.float64)
        self.theta += np.einsum("kmd,kd->km", self.jacobian, new - self._centers)
        self._centers = new

    def learn(self, x: np.ndarray, x0: np.ndarray | None = None, y0: np.ndarray | None = None,
              dx: np.ndarray | None = None, dy: np.ndarray | None = None, adapt: bool = True,
              advance: bool = True, coop_range: float | None = None, rate_floor: float = 0.0,
              aux_features: np.ndarray | None = None, aux_target: float | None = None) -> np.ndarray:
        """One learning step for stimulus x (it picks the winner and the neighbourhood).

        ``(x0, y0)``: an observed input/output pair (output y0 led to input x0),
        corrects theta.  ``(dx, dy)``: an observed displacement, corrects the
        Jacobians.  Either may be None (e.g. when the camera lost the gripper).
        ``adapt``: also move the prototypes one neural gas step towards x.
        ``advance``: count this as a learning step (the schedules advance); pass
        False for extra observations within the same trial.
        ``coop_range``: use this lambda_c instead of the schedule's (e.g. a fixed
        range for continued learning after training, when a drift moves all units alike).
        ``rate_floor``: eps_theta and eps_A are at least this (continued learning).
        ``(aux_features, aux_target)``: an observed pair (features e0, further output r0)
        for the further 1-D output (``aux_dim > 0``), learned with the same weights h.
        Returns the cooperation weights h used.
        """
        self._check_ready()
        x = np.asarray(x, np.float64)
        t = self.t_
        lam_c = float(self.coop_schedule.values(t, t + 1)[0]) if coop_range is None else float(coop_range)
        eps_t = max(float(self.theta_schedule.values(t, t + 1)[0]), rate_floor)
        eps_a = max(float(self.jacobian_schedule.values(t, t + 1)[0]), rate_floor)
        h = self.neighbourhood(x, lam_c)
        k = np.nonzero(h)[0]
        hk = h[k]
        if dx is not None and dy is not None:
            dx, dy = np.asarray(dx, np.float64), np.asarray(dy, np.float64)
            n2 = float(dx @ dx)
            if n2 > 0 and np.all(np.isfinite(dx)) and np.all(np.isfinite(dy)):
                err = dy - self.jacobian[k] @ dx                       # (K, M)
                self.jacobian[k] += (eps_a * hk)[:, None, None] * err[:, :, None] * dx[None, None, :] / n2
        if x0 is not None and y0 is not None:
            x0, y0 = np.asarray(x0, np.float64), np.asarray(y0, np.float64)
            if np.all(np.isfinite(x0)) and np.all(np.isfinite(y0)):
                pred = self.theta[k] + np.einsum("kmd,kd->km", self.jacobian[k], x0 - self._centers[k])
                self.theta[k] += (eps_t * hk)[:, None] * (y0 - pred)
        if aux_features is not None and aux_target is not None:
            e0, r0 = self._aux_features(aux_features), float(aux_target)
            xa = x if x0 is None else np.asarray(x0, np.float64)
            if np.all(np.isfinite(e0)) and np.isfinite(r0) and np.all(np.isfinite(xa)):
                eps_r = max(float(self.aux_schedule.values(t, t + 1)[0]), rate_floor)
                z = self._aux_inputs(k, xa, e0)                                   # (K, E [+ D])
                err = r0 - self.aux_theta[k] - np.einsum("ke,ke->k", self.aux_grad[k], z)
                step = eps_r * hk * err / (1.0 + np.einsum("ke,ke->k", z, z))
                self.aux_theta[k] += step
                self.aux_grad[k] += step[:, None] * z
        if adapt:
            self.adapt_prototypes(x)
        if advance:
            self.t_ += 1
        return h

    # ------------------------------------------------------------ persistence
    def get_state(self) -> dict[str, Any]:
        """Arrays and counters that restore this map exactly (see :meth:`set_state`)."""
        self._check_ready()
        gas = self.gas.get_state()
        state = {"theta": self.theta.copy(), "jacobian": self.jacobian.copy(), "t": int(self.t_),
                 "gas_weights": gas["weights"], "gas_t": int(gas["t"]), "gas_seed": int(gas["seed"])}
        if "edge_age" in gas:
            state["gas_edge_age"] = gas["edge_age"]
        if self.aux_dim:
            state["aux_theta"], state["aux_grad"] = self.aux_theta.copy(), self.aux_grad.copy()
        return state

    def set_state(self, state: dict[str, Any]) -> None:
        th = np.asarray(state["theta"], np.float64)
        jac = np.asarray(state["jacobian"], np.float64)
        if th.shape != (self.n_units, self.out_dim) or jac.shape != (self.n_units, self.out_dim, self.in_dim):
            raise ConfigError("state", f"theta/jacobian shapes {th.shape}/{jac.shape} do not fit "
                                       f"N={self.n_units}, M={self.out_dim}, D={self.in_dim}")
        gas = {"weights": np.asarray(state["gas_weights"]), "t": int(state["gas_t"]),
               "seed": int(state["gas_seed"]), "periods": np.zeros(self.in_dim)}
        if "gas_edge_age" in state:
            gas["edge_age"] = np.asarray(state["gas_edge_age"])
        self.gas.set_state(gas)
        if self.aux_dim:
            if "aux_theta" not in state or "aux_grad" not in state:
                raise ConfigError("state", f"this map has aux_dim={self.aux_dim} but the state has no "
                                           "aux_theta/aux_grad")
            r = np.asarray(state["aux_theta"], np.float64)
            c = np.asarray(state["aux_grad"], np.float64)
            if r.shape != (self.n_units,) or c.shape != (self.n_units, self._aux_width):
                raise ConfigError("state", f"aux shapes {r.shape}/{c.shape} do not fit N={self.n_units}, "
                                           f"E={self.aux_dim} (+D offsets if aux_offset_scale > 0)")
            self.aux_theta, self.aux_grad = r.copy(), c.copy()
        self.theta, self.jacobian, self.t_ = th.copy(), jac.copy(), int(state["t"])
        self._centers = self.gas.cluster_centers_.astype(np.float64)

    def __repr__(self) -> str:
        return (f"LocalLinearMap(n_units={self.n_units}, in_dim={self.in_dim}, out_dim={self.out_dim}, "
                f"cooperation={self.cooperation!r}, aux_dim={self.aux_dim})")
