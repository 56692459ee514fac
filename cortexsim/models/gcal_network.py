"""GCAL's network state on the device: weights, thresholds, activities, and one iteration.

The equations are in :mod:`cortexsim.kernels.gcal`; this module allocates the
arrays, draws the initial weights (as Topographica's GCAL does: afferent and
inhibitory fields uniform noise under a Gaussian, the excitatory field a
plain Gaussian, each L1-normalised) and runs the kernels in order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..kernels.gcal import make_gcal_kernel
from ..kernels.gcal_geometry import GCALGeometry, gaussian_on, lateral_inside

#: The device arrays of a network, with their roles (saved in checkpoints).
STATE_ARRAYS = ("w_aff", "w_exc", "w_inh", "theta", "avg")


@dataclass(frozen=True)
class GCALParams:
    """Resolved model constants (Stevens et al. 2013, Methods; names as there)."""

    sigma_c: float = 0.037
    sigma_s: float = 0.15
    lgn_strength: float = 14.0
    gain_control: bool = True
    sigma_gc: float = 0.125
    gc_strength: float = 0.6
    gc_k: float = 0.11
    aff_strength: float = 1.5
    exc_strength: float = 1.7
    sigma_exc: float = 0.025
    inh_strength: float = 1.4
    sigma_inh: float = 0.075
    aff_lr: float = 0.1
    inh_lr: float = 0.3
    n_settle: int = 16
    homeostasis: bool = True
    theta_init: float = 0.15
    beta: float = 0.991
    lam: float = 0.01
    mu: float = 0.024


def lgn_kernels(geom: GCALGeometry, p: GCALParams) -> tuple[np.ndarray, np.ndarray]:
    """(ON centre-surround field on the retina, gain-control field on the LGN): float32.

    DoG = G(sigma_c)/sum - G(sigma_s)/sum, each normalised over the same disk,
    so the field sums to 0 (a uniform retina gives no response).
    """
    dog = (gaussian_on(geom.lgn_field, geom.retina_density, p.sigma_c)
           - gaussian_on(geom.lgn_field, geom.retina_density, p.sigma_s))
    return dog.astype(np.float32), gaussian_on(geom.gc_field, geom.lgn_density, p.sigma_gc).astype(np.float32)


def initial_weights(geom: GCALGeometry, p: GCALParams, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Initial w_aff (N, 2, Pa), w_exc (N, Pe), w_inh (N, Pi), each field summing to 1."""
    N = geom.n_v1 ** 2
    r_aff = geom.aff_field.radius_units / geom.lgn_density
    ga = np.exp(-geom.aff_field.distance2(geom.lgn_density) / (2 * r_aff ** 2))  # Gaussian of size 2 r_aff
    w_aff = rng.uniform(0, 1, (N, 2, geom.aff_field.size)) * ga[None, None, :]
    w_aff /= w_aff.sum(axis=(1, 2), keepdims=True)
    inside_e = lateral_inside(geom.n_v1, geom.exc_field)
    w_exc = np.exp(-geom.exc_field.distance2(geom.v1_density) / (2 * p.sigma_exc ** 2))[None, :] * inside_e
    w_exc /= w_exc.sum(axis=1, keepdims=True)
    inside_i = lateral_inside(geom.n_v1, geom.inh_field)
    gi = np.exp(-geom.inh_field.distance2(geom.v1_density) / (2 * p.sigma_inh ** 2))
    w_inh = rng.uniform(0, 1, (N, geom.inh_field.size)) * gi[None, :] * inside_i
    w_inh /= w_inh.sum(axis=1, keepdims=True)
    return {"w_aff": w_aff.astype(np.float32), "w_exc": w_exc.astype(np.float32),
            "w_inh": w_inh.astype(np.float32)}


class GCALNetwork:
    """The device arrays and the iteration of one GCAL network (geometry and constants fixed)."""

    def __init__(self, geom: GCALGeometry, params: GCALParams, sparse: bool = True):
        """``sparse``: settle reading only the active V1 units (the default; ``False`` is the dense
        loop over every lateral connection, kept as the reference and for benchmarks)."""
        import taichi as ti

        self.geom, self.params = geom, params
        N, NL = geom.n_v1 ** 2, geom.n_lgn
        self.kernel = make_gcal_kernel(geom, params.gain_control, params.n_settle, sparse)
        f32 = ti.f32
        self.w_aff = ti.ndarray(f32, shape=(N, 2, geom.aff_field.size))
        self.w_exc = ti.ndarray(f32, shape=(N, geom.exc_field.size))
        self.w_inh = ti.ndarray(f32, shape=(N, geom.inh_field.size))
        self.theta = ti.ndarray(f32, shape=(N,))
        self.avg = ti.ndarray(f32, shape=(N,))
        self.aff_in = ti.ndarray(f32, shape=(N,))
        n_pad = self.kernel.padded_side ** 2  # activity with a zero border (kernels.gcal)
        self.act = [ti.ndarray(f32, shape=(n_pad,)), ti.ndarray(f32, shape=(n_pad,))]
        for a in self.act:
            a.from_numpy(np.zeros(n_pad, np.float32))
        self.lgn_aff, self.on1, self.off1, self.on, self.off = (ti.ndarray(f32, shape=(NL, NL)) for _ in range(5))
        dog, gcw = lgn_kernels(geom, params)
        self.dog = ti.ndarray(f32, shape=dog.shape)
        self.dog.from_numpy(dog)
        self.gcw = ti.ndarray(f32, shape=gcw.shape)
        self.gcw.from_numpy(gcw)
        counts_i = lateral_inside(geom.n_v1, geom.inh_field).sum(axis=1)
        # Topographica's per-connection rate: the projection's rate over the field's size
        self.inh_rate = ti.ndarray(f32, shape=(N,))
        self.inh_rate.from_numpy((params.inh_lr / counts_i).astype(np.float32))
        self.aff_rate = params.aff_lr / geom.aff_field.size
        self._retina = None
        self.exc_bound = 0.0  # set with the weights (set_arrays)

    def set_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        # the sparse settling skips inhibitory sums that cannot matter, which needs w_inh >= 0
        # (kernels.gcal); the initial weights are and eq. 5 keeps them so
        if np.any(np.asarray(arrays["w_inh"]) < 0):
            raise ConfigError("w_inh", "must be non-negative (GCAL's weights are)")
        for name in STATE_ARRAYS:
            getattr(self, name).from_numpy(np.ascontiguousarray(arrays[name], np.float32))
        # a bound on gamma_E sum_p w_exc[j, p] (the fixed excitatory fields), with room for rounding
        self.exc_bound = float(np.abs(np.asarray(arrays["w_exc"], np.float64)).sum(axis=1).max()
                               * self.params.exc_strength * (1 + 1e-4))

    def get_arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name).to_numpy() for name in STATE_ARRAYS}

    def initialize(self, rng: np.random.Generator) -> None:
        N = self.geom.n_v1 ** 2
        w = initial_weights(self.geom, self.params, rng)
        self.set_arrays({**w, "theta": np.full(N, self.params.theta_init, np.float32),
                         "avg": np.full(N, self.params.mu, np.float32)})

    def _upload(self, images: np.ndarray):
        import taichi as ti

        images = np.ascontiguousarray(images, np.float32)
        if self._retina is None or self._retina.shape != images.shape:
            self._retina = ti.ndarray(ti.f32, shape=images.shape)
        self._retina.from_numpy(images)
        return self._retina

    def _present(self, retina, t: int, learn: bool) -> None:
        p = self.params
        args = {"retina": retina, "t": int(t), "dog": self.dog, "gcw": self.gcw, "aff": self.lgn_aff,
                "on1": self.on1, "off1": self.off1, "on": self.on, "off": self.off, "w_aff": self.w_aff,
                "w_exc": self.w_exc, "w_inh": self.w_inh, "aff_in": self.aff_in, "act_a": self.act[0],
                "act_b": self.act[1], "theta": self.theta, "avg": self.avg, "inh_rate": self.inh_rate,
                "lgn_strength": p.lgn_strength, "gc_strength": p.gc_strength, "gc_k": p.gc_k,
                "aff_strength": p.aff_strength, "exc_strength": p.exc_strength, "inh_strength": -p.inh_strength,
                "exc_bound": self.exc_bound,
                "aff_rate": self.aff_rate, "beta": p.beta, "lam": p.lam if p.homeostasis else 0.0, "mu": p.mu}
        self.kernel.present(args, learn)

    def train(self, images: np.ndarray) -> None:
        """One GCAL iteration per retina image (n, R, R): settle, then learn."""
        retina = self._upload(images)
        for t in range(images.shape[0]):
            self._present(retina, t, learn=True)

    def respond(self, images: np.ndarray) -> np.ndarray:
        """Settled V1 activity (n, H, W) for each image, with learning and homeostasis off."""
        retina = self._upload(images)
        n = self.geom.n_v1
        out = np.empty((images.shape[0], n, n), np.float32)
        for t in range(images.shape[0]):
            self._present(retina, t, learn=False)
            out[t] = self.v1_activity()
        return out

    def v1_activity(self, act=None) -> np.ndarray:
        """(H, W) V1 activity without the padding (the last settled state by default)."""
        pad, side, n = self.kernel.pad, self.kernel.padded_side, self.geom.n_v1
        a = (self.act[self.kernel.final_buffer] if act is None else act).to_numpy()
        return a.reshape(side, side)[pad:pad + n, pad:pad + n]

    def lgn_activity(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ON, OFF) LGN activity for one retina image."""
        retina = self._upload(image[None])
        p = self.params
        self.kernel.lgn(retina, 0, self.dog, self.gcw, self.lgn_aff, self.on1, self.off1, self.on, self.off,
                        p.lgn_strength, p.gc_strength, p.gc_k)
        return self.on.to_numpy(), self.off.to_numpy()
