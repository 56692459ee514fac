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
from ..kernels.gcal import MAX_IMAGES, make_gcal_kernel
from ..kernels.gcal_geometry import GCALGeometry, gaussian_on, lateral_inside

#: Images whose LGN activity is computed in one launch (the LGN depends on the retina alone).
LGN_BLOCK = MAX_IMAGES

#: The device arrays of a network, with their roles (saved in checkpoints).
STATE_ARRAYS = ("w_aff", "w_exc", "w_inh", "theta", "avg")

#: The state's weight arrays and their fields (the device holds them in the fields' patch layouts).
PATCHED = {"w_aff": "aff", "w_exc": "exc", "w_inh": "inh"}


def _device(values: np.ndarray):
    """A float32 Taichi ndarray holding ``values``."""
    import taichi as ti

    arr = ti.ndarray(ti.f32, shape=values.shape)
    arr.from_numpy(np.ascontiguousarray(values, np.float32))
    return arr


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
    theta_init: float = 0.2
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
        # the weights live in the kernels' patch layouts (kernels.gcal_geometry.PatchLayout);
        self.patches = self.kernel.patches
        # set_arrays and get_arrays convert from and to one weight per offset of the field; flat,
        # since the kernels' field sums vectorise only on a 1-D index
        self.w_aff = ti.ndarray(f32, shape=(N * 2 * self.patches["aff"].size,))
        self.w_exc = ti.ndarray(f32, shape=(N * self.patches["exc"].size,))
        self.w_inh = ti.ndarray(f32, shape=(N * self.patches["inh"].size,))
        self.theta = ti.ndarray(f32, shape=(N,))
        self.avg = ti.ndarray(f32, shape=(N,))
        self.aff_in = ti.ndarray(f32, shape=(N,))
        n_pad = self.kernel.padded_side ** 2  # activity with a zero border (kernels.gcal)
        self.act = [ti.ndarray(f32, shape=(n_pad,)), ti.ndarray(f32, shape=(n_pad,))]
        for a in self.act:
            a.from_numpy(np.zeros(n_pad, np.float32))
        self._lgn: dict[str, object] = {}  # a block of images' LGN arrays (_lgn_arrays)
        dog, gcw = lgn_kernels(geom, params)
        self.dog, self.gcw = (_device(self.patches[k].scatter(w)) for k, w in (("lgn", dog), ("gc", gcw)))
        # Topographica's per-connection rate: the projection's rate over the size of its field's
        # template (CFPLearningFn.constant_sum_connection_rate with proj.n_units), the same for a
        # unit whose field the sheet's edge cuts (kept per unit: the kernels read an array)
        self.inh_rate = ti.ndarray(f32, shape=(N,))
        self.inh_rate.from_numpy(np.full(N, params.inh_lr / geom.inh_field.size, np.float32))
        self.aff_rate = params.aff_lr / geom.aff_field.size
        self._retina = None
        self.on_cpu = ti.lang.impl.current_cfg().arch in (ti.x64, ti.arm64)

    def set_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        # eq. 5's divisive normalisation is an L1 normalisation only for non-negative weights; the
        # initial weights are and eq. 5 keeps them so
        if np.any(np.asarray(arrays["w_inh"]) < 0):
            raise ConfigError("w_inh", "must be non-negative (GCAL's weights are)")
        for name in STATE_ARRAYS:
            value = np.asarray(arrays[name], np.float32)
            if name in PATCHED:
                value = self.patches[PATCHED[name]].scatter(value).reshape(-1)
            getattr(self, name).from_numpy(np.ascontiguousarray(value))

    def state_shapes(self) -> dict[str, tuple]:
        """The shape of each state array as :meth:`set_arrays` takes it and :meth:`get_arrays` gives it."""
        N, g = self.geom.n_v1 ** 2, self.geom
        return {"w_aff": (N, 2, g.aff_field.size), "w_exc": (N, g.exc_field.size), "w_inh": (N, g.inh_field.size),
                "theta": (N,), "avg": (N,)}

    def get_arrays(self) -> dict[str, np.ndarray]:
        """The state arrays, each weight array with one weight per offset of its field (the
        layout of :func:`initial_weights`)."""
        out = {name: getattr(self, name).to_numpy() for name in STATE_ARRAYS}
        N = self.geom.n_v1 ** 2
        for name, field in PATCHED.items():
            shape = (N, 2, -1) if name == "w_aff" else (N, -1)
            out[name] = self.patches[field].gather(out[name].reshape(shape))
        return out

    def initialize(self, rng: np.random.Generator) -> None:
        N = self.geom.n_v1 ** 2
        w = initial_weights(self.geom, self.params, rng)
        self.set_arrays({**w, "theta": np.full(N, self.params.theta_init, np.float32),
                         "avg": np.full(N, self.params.mu, np.float32)})

    def _lgn_arrays(self, n: int) -> dict:
        """The LGN arrays of a block of ``n`` images (kept and reused; grown when a block is larger)."""
        import taichi as ti

        if self._lgn.get("n", 0) < n:
            NL, slack = self.geom.n_lgn, self.kernel.overhang
            self._lgn = {"aff": ti.ndarray(ti.f32, shape=(n, NL, NL))}
            for name in ("on1", "off1", "on", "off"):
                # zeroed: a patch row reads past the units the kernels write (weight 0, but the
                # value must be finite)
                self._lgn[name] = _device(np.zeros(n * NL * NL + slack, np.float32))
            self._lgn["n"] = n
        return self._lgn

    def run_lgn(self, images: np.ndarray, full: bool = False) -> dict:
        """LGN activity of every image of ``images`` (n, R, R), in one launch."""
        import taichi as ti

        n = images.shape[0]
        # read flat (kernels.gcal), with slack for the patch rows' overhang
        images = np.concatenate([np.asarray(images, np.float32).reshape(-1), np.zeros(self.kernel.overhang, np.float32)])
        if self._retina is None or self._retina.shape != images.shape:
            self._retina = ti.ndarray(ti.f32, shape=images.shape)
        self._retina.from_numpy(images)
        lg, p = self._lgn_arrays(n), self.params
        self.kernel.lgn_block(self._retina, n, self.dog, self.gcw, lg["aff"], lg["on1"], lg["off1"],
                              lg["on"], lg["off"], p.lgn_strength, p.gc_strength, p.gc_k, full)
        return lg

    def _v1_args(self, lg: dict) -> dict:
        p = self.params
        return {"on": lg["on"], "off": lg["off"], "w_aff": self.w_aff, "w_exc": self.w_exc, "w_inh": self.w_inh, "aff_in": self.aff_in,
                "act_a": self.act[0], "act_b": self.act[1], "theta": self.theta, "avg": self.avg,
                "inh_rate": self.inh_rate, "aff_strength": p.aff_strength, "exc_strength": p.exc_strength,
                "inh_strength": -p.inh_strength, "aff_rate": self.aff_rate, "beta": p.beta,
                "lam": p.lam if p.homeostasis else 0.0, "mu": p.mu}

    def _blocks(self, images: np.ndarray):
        """(first image, number of images, V1's arguments) per block of LGN_BLOCK images, the
        block's LGN computed."""
        for start in range(0, images.shape[0], LGN_BLOCK):
            part = images[start:start + LGN_BLOCK]
            yield start, part.shape[0], self._v1_args(self.run_lgn(part))

    def train(self, images: np.ndarray, two_core: bool | None = None) -> None:
        """One GCAL iteration per retina image (n, R, R): settle, then learn.  ``two_core``: run
        V1 as one launch per block on two threads (:mod:`cortexsim.kernels.gcal_two_core`;
        default: on the CPU) or as one compute graph per iteration; the two agree to float32
        rounding."""
        two_core = self.on_cpu if two_core is None else two_core
        for _start, n, args in self._blocks(images):
            if two_core:
                self.kernel.two_core().train(args, 0, n)
            else:
                for t in range(n):
                    self.kernel.present({**args, "t": t}, learn=True)

    def respond(self, images: np.ndarray, two_core: bool | None = None) -> np.ndarray:
        """Settled V1 activity (n, H, W) for each image, with learning and homeostasis off
        (``two_core`` as in :meth:`train`)."""
        import taichi as ti

        two_core = self.on_cpu if two_core is None else two_core
        side = self.geom.n_v1
        out = np.empty((images.shape[0], side, side), np.float32)
        for start, n, args in self._blocks(images):
            if two_core:
                got = ti.ndarray(ti.f32, shape=(n, side * side))
                self.kernel.two_core().respond(args, 0, n, got)
                out[start:start + n] = got.to_numpy().reshape(n, side, side)
            else:
                for t in range(n):
                    self.kernel.present({**args, "t": t}, learn=False)
                    out[start + t] = self.v1_activity()
        return out

    def afferent_response(self, images: np.ndarray) -> np.ndarray:
        """V1's afferent response gamma_A sum_i w_ij eta_i (n, H, W) to each image: no settling, no
        threshold (Stevens et al. 2013 measure their maps so; ``respond`` gives the settled one)."""
        import taichi as ti

        side = self.geom.n_v1
        out = np.empty((images.shape[0], side, side), np.float32)
        for start, n, args in self._blocks(images):
            got = ti.ndarray(ti.f32, shape=(n, side * side))
            self.kernel.afferent_block(n, args["on"], args["off"], self.w_aff, got, self.params.aff_strength)
            out[start:start + n] = got.to_numpy().reshape(n, side, side)
        return out

    def v1_activity(self, act=None) -> np.ndarray:
        """(H, W) V1 activity without the padding (the last settled state by default)."""
        pad, side, n = self.kernel.pad, self.kernel.padded_side, self.geom.n_v1
        a = (self.act[self.kernel.final_buffer] if act is None else act).to_numpy()
        return a.reshape(side, side)[pad:pad + n, pad:pad + n]

    def lgn_activity(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ON, OFF) LGN activity for one retina image, on every LGN unit."""
        lg = self.run_lgn(image[None], full=True)
        NL = self.geom.n_lgn
        return (lg["on"].to_numpy()[:NL * NL].reshape(NL, NL), lg["off"].to_numpy()[:NL * NL].reshape(NL, NL))
