"""GCAL: gain control, adaptation, laterally connected (Stevens, Law, Antolík & Bednar 2013).

A retina, LGN ON/OFF sheets with contrast-gain control, and a V1 sheet with
learned afferent and lateral inhibitory connections, fixed lateral
excitation and a homeostatic threshold; the equations are in
:mod:`cortexsim.kernels.gcal`, the sheets in :mod:`cortexsim.kernels.gcal_geometry`.
The L model of the same paper (no gain control, fixed threshold) is
``GCAL(gain_control=False, homeostasis=False)``: as in the paper, every model
has gamma_O = 14 and gamma_A = 1.5 and starts from theta = 0.2 (Methods, and its
model file models/stevens.jn13/gcal.ty in Topographica); without gain control the
LGN's divisor is k = 1.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from sklearn.base import BaseEstimator

from ..errors import ConfigError
from ..features.gcal_stimuli import ElongatedGaussians
from ..kernels.gcal_geometry import GCALGeometry, make_geometry
from ..validation import check_arch, check_int, check_number, check_seed
from .gcal_network import GCALNetwork, GCALParams
from .persist import Persistent, track_device_state

#: Stimuli are drawn in blocks of this many iterations, block k from default_rng([seed, 0, k]).
BLOCK_ITERATIONS = 4096
#: Retina images rendered and uploaded at once (bounds the memory of a chunk).
RENDER_CHUNK = 256


def training_source(area: float, contrast: float, n_patterns: int | None = None) -> ElongatedGaussians:
    """GCAL's training patterns for a V1 of side ``area``: ``n_patterns`` Gaussians per image
    (None: 2 per unit area, as Topographica), centred anywhere over V1 and a 0.25 margin,
    at ``contrast`` percent."""
    n = max(1, int(2 * area * area)) if n_patterns is None else n_patterns
    return ElongatedGaussians(n_patterns=n, contrast=contrast / 100.0, bound=area / 2 + 0.25)


def _is_source(x: object) -> bool:
    return hasattr(x, "render") and hasattr(x, "sample") and not isinstance(x, np.ndarray)


class GCAL(Persistent, BaseEstimator):
    """The GCAL model of V1 development as a scikit-learn estimator.

    Parameters
    ----------
    area : side of the simulated V1 square (sheet units; the paper's 1.5, analysed over the central 1).
    v1_density, lgn_density, retina_density : units per sheet unit (the paper: 98, 24, 24).
    n_iterations : training iterations for :meth:`fit` (the paper: 20,000).
    contrast : the training patterns' contrast in percent (Topographica's scale = contrast / 100).
    n_patterns : Gaussians per image; None: 2 per unit area of V1, as Topographica.
    gain_control, homeostasis : GCAL's mechanisms; both False is the L model.
    lgn_strength, aff_strength : gamma_O and gamma_A (14, 1.5, for every model as in the paper).
    exc_strength, inh_strength : gamma_E and |gamma_I| (1.7, 1.4).
    aff_lr, inh_lr : learning rates of the afferent and lateral inhibitory projections (0.1, 0.3),
        divided by the number of connections of each field.
    n_settle : settling steps per iteration (16).
    theta_init, smoothing, homeostatic_rate, target_activity : theta(0) 0.2, beta 0.991, lambda 0.01, mu 0.024.
    random_state : seed (None: fresh entropy); arch : Taichi backend (None: the environment's).

    Attributes
    ----------
    geometry_ : the sheets (:class:`cortexsim.kernels.gcal_geometry.GCALGeometry`).
    params_ : the resolved constants (:class:`cortexsim.models.gcal_network.GCALParams`).
    t_ : iterations done; seed_ : the seed used.
    weights_ : afferent weights (H*W, 2, P): each V1 unit's ON and OFF fields.
    threshold_ : (H, W) homeostatic thresholds; average_activity_ : (H, W) smoothed activity.
    """

    _kind = "gcal"
    _device_attrs = ()
    _compiled_attrs = ()

    def __init__(self, area: float = 1.0, v1_density: float = 48.0, lgn_density: float = 24.0,
                 retina_density: float = 24.0, n_iterations: int = 20_000, contrast: float = 100.0,
                 n_patterns: int | None = None, gain_control: bool = True, homeostasis: bool = True,
                 lgn_strength: float = 14.0, aff_strength: float = 1.5,
                 exc_strength: float = 1.7, inh_strength: float = 1.4, aff_lr: float = 0.1, inh_lr: float = 0.3,
                 n_settle: int = 16, theta_init: float = 0.2, smoothing: float = 0.991,
                 homeostatic_rate: float = 0.01, target_activity: float = 0.024,
                 random_state: int | None = None, arch: str | None = None):
        self.area = area
        self.v1_density = v1_density
        self.lgn_density = lgn_density
        self.retina_density = retina_density
        self.n_iterations = n_iterations
        self.contrast = contrast
        self.n_patterns = n_patterns
        self.gain_control = gain_control
        self.homeostasis = homeostasis
        self.lgn_strength = lgn_strength
        self.aff_strength = aff_strength
        self.exc_strength = exc_strength
        self.inh_strength = inh_strength
        self.aff_lr = aff_lr
        self.inh_lr = inh_lr
        self.n_settle = n_settle
        self.theta_init = theta_init
        self.smoothing = smoothing
        self.homeostatic_rate = homeostatic_rate
        self.target_activity = target_activity
        self.random_state = random_state
        self.arch = arch

    # ------------------------------------------------------------- checking
    def __sklearn_is_fitted__(self) -> bool:
        return "t_" in self.__dict__

    def _check_fitted(self) -> None:
        from sklearn.utils.validation import check_is_fitted

        check_is_fitted(self)

    def _resolve(self) -> tuple[GCALGeometry, GCALParams, ElongatedGaussians]:
        """Check every parameter (ConfigError naming it); the geometry, constants and training source."""
        for name in ("gain_control", "homeostasis"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ConfigError(name, f"must be true or false, got {getattr(self, name)!r}")
        area = check_number(self.area, "area", 0.0, 100.0, low_open=True)
        dens = {k: check_number(getattr(self, k), k, 1.0, 1000.0) for k in
                ("v1_density", "lgn_density", "retina_density")}
        n_v1 = round(area * dens["v1_density"])
        if n_v1 < 4 or n_v1 > 2048:
            raise ConfigError("v1_density", f"area x v1_density must give 4 to 2048 units per side, got {n_v1}")
        check_int(self.n_iterations, "n_iterations", 1)
        contrast = check_number(self.contrast, "contrast", 0.0, 1000.0)
        n_patterns = None if self.n_patterns is None else check_int(self.n_patterns, "n_patterns", 1, 1000)
        gc = bool(self.gain_control)
        lgn_s = check_number(self.lgn_strength, "lgn_strength", 0.0, 1e4)
        aff_s = check_number(self.aff_strength, "aff_strength", 0.0, 1e4)
        params = GCALParams(
            lgn_strength=lgn_s, gain_control=gc, aff_strength=aff_s,
            exc_strength=check_number(self.exc_strength, "exc_strength", 0.0, 1e4),
            inh_strength=check_number(self.inh_strength, "inh_strength", 0.0, 1e4),
            aff_lr=check_number(self.aff_lr, "aff_lr", 0.0, 1e3),
            inh_lr=check_number(self.inh_lr, "inh_lr", 0.0, 1e3),
            n_settle=check_int(self.n_settle, "n_settle", 1, 1000),
            homeostasis=bool(self.homeostasis),
            theta_init=check_number(self.theta_init, "theta_init", -1e3, 1e3),
            beta=check_number(self.smoothing, "smoothing", 0.0, 1.0, high_open=True),
            lam=check_number(self.homeostatic_rate, "homeostatic_rate", 0.0, 1.0),
            mu=check_number(self.target_activity, "target_activity", 0.0, 1e3))
        check_seed(self.random_state)
        check_arch(self.arch)
        geom = make_geometry(area=area, **dens)
        return geom, params, training_source(area, contrast, n_patterns)

    # ------------------------------------------------------------- training
    def initialize(self, X: object = None) -> "GCAL":
        """Check the parameters, seed, allocate and draw the initial weights (``X`` is ignored)."""
        from ..backend import current_arch, ensure_init

        for key in [k for k in self.__dict__ if k.endswith("_") and not k.startswith("__")]:
            del self.__dict__[key]
        self.__dict__.pop("_net", None)
        self.__dict__.pop("_host_state", None)
        geom, params, source = self._resolve()
        if current_arch() is None:
            ensure_init(self.arch)
        seed = check_seed(self.random_state)
        self.seed_ = int(np.random.SeedSequence().entropy % (2 ** 63)) if seed is None else seed
        self.geometry_, self.params_, self.source_ = geom, params, source
        self._net = GCALNetwork(geom, params)
        self._net.initialize(np.random.default_rng([self.seed_, 1]))
        track_device_state(self)
        self.t_ = 0
        return self

    def fit(self, X: np.ndarray | None = None, y: None = None,
            progress: Callable[[int, int], None] | None = None) -> "GCAL":
        """Initialise and train: on ``X`` (retina images (n, R, R), one iteration each) or, with
        ``X`` None or a stimulus source (``sample(n, rng)`` and ``render(params, centres)``, as
        :class:`cortexsim.features.gcal_stimuli.ElongatedGaussians`), for ``n_iterations``
        iterations of its patterns, block-seeded (``y`` is ignored)."""
        self.initialize()
        if X is None or _is_source(X):
            self.train_steps(X, self.n_iterations, progress=progress)
        else:
            self.partial_fit(X)
        return self

    def partial_fit(self, X: np.ndarray | None = None, y: None = None, n_iterations: int = 1000) -> "GCAL":
        """Continue training: one iteration per retina image of ``X`` (n, R, R), or
        ``n_iterations`` of the training patterns when ``X`` is None.  The first call initialises."""
        if not self.__sklearn_is_fitted__():
            self.initialize()
        if X is None or _is_source(X):
            self.train_steps(X, check_int(n_iterations, "n_iterations", 1))
            return self
        images = self._check_images(X)
        for i in range(0, images.shape[0], RENDER_CHUNK):
            part = images[i:i + RENDER_CHUNK]
            self._network.train(part)
            self.t_ += part.shape[0]
        return self

    def _check_images(self, X) -> np.ndarray:
        R = self.geometry_.n_retina
        x = np.asarray(X, dtype=np.float32)
        if x.ndim == 2:
            x = x[None]
        if x.ndim != 3 or x.shape[1:] != (R, R) or x.shape[0] == 0:
            raise ConfigError("X", f"must be retina images of shape (n, {R}, {R}), got {np.shape(X)}")
        if not np.isfinite(x).all():
            raise ConfigError("X", "contains NaN or infinite values")
        return x

    def block_stimuli(self, block: int, source: object = None) -> np.ndarray:
        """Pattern parameters of block ``block`` (BLOCK_ITERATIONS images) of ``source`` (default: the
        model's own), from ``default_rng([seed_, 0, block])``: chunking and resuming never change the stream."""
        src = self.source_ if source is None else source
        return src.sample(BLOCK_ITERATIONS, np.random.default_rng([self.seed_, 0, block]))

    def train_steps(self, source: object, n: int, progress: Callable[[int, int], None] | None = None,
                    should_stop: Callable[[], bool] | None = None) -> int:
        """Run up to ``n`` more iterations on the training patterns (``source``: None or the model's
        :class:`ElongatedGaussians`; the stream is block-seeded).  Stops between chunks when
        ``should_stop()`` is true; returns the iteration reached."""
        self._check_fitted()
        src = self.source_ if source is None else source
        target = self.t_ + check_int(n, "n", 0)
        centres = self.geometry_.retina_centres
        while self.t_ < target:
            if should_stop is not None and should_stop():
                break
            block = self.t_ // BLOCK_ITERATIONS
            end = min(target, self.t_ + RENDER_CHUNK, (block + 1) * BLOCK_ITERATIONS)
            params = self.block_stimuli(block, src)[self.t_ - block * BLOCK_ITERATIONS:end - block * BLOCK_ITERATIONS]
            self._network.train(src.render(params, centres))
            self.t_ = end
            if progress is not None:
                progress(self.t_, target)
        return self.t_

    # -------------------------------------------------------------- queries
    @property
    def _network(self) -> GCALNetwork:
        net = self.__dict__.get("_net")
        if net is None:  # unpickled or restored: rebuild on the current arch
            from ..backend import current_arch, ensure_init

            if current_arch() is None:
                ensure_init(self.arch)
            net = GCALNetwork(self.geometry_, self.params_)
            net.set_arrays(self.__dict__.pop("_host_state"))
            self._net = net
            track_device_state(self)
        return net

    def respond(self, images: np.ndarray) -> np.ndarray:
        """Settled V1 activity (n, H, W) to retina images (n, R, R), without learning."""
        self._check_fitted()
        return self._network.respond(self._check_images(images))

    def afferent_response(self, images: np.ndarray) -> np.ndarray:
        """V1's afferent response gamma_A sum_i w_ij eta_i (n, H, W) to retina images (n, R, R): no
        settling, no threshold.  Stevens et al. (2013) measure their maps from it (their
        analysis code's measure_FF: the response before settling, output functions off), so
        it reads the afferent weights; :meth:`respond` gives the settled activity."""
        self._check_fitted()
        return self._network.afferent_response(self._check_images(images))

    @property
    def retina_centres_(self) -> np.ndarray:
        """Sheet coordinates of the retina's unit centres along each axis (rows: y, columns: x)."""
        return self.geometry_.retina_centres

    @property
    def v1_centres_(self) -> np.ndarray:
        return self.geometry_.v1_centres

    @property
    def weights_(self) -> np.ndarray:
        self._check_fitted()
        return self._network.get_arrays()["w_aff"]

    @property
    def threshold_(self) -> np.ndarray:
        self._check_fitted()
        n = self.geometry_.n_v1
        return self._network.theta.to_numpy().reshape(n, n)

    @property
    def average_activity_(self) -> np.ndarray:
        self._check_fitted()
        n = self.geometry_.n_v1
        return self._network.avg.to_numpy().reshape(n, n)

    # ------------------------------------------------------- state, pickling
    def get_state(self) -> dict:
        """Everything needed to continue training exactly where it stopped."""
        self._check_fitted()
        return {**self._network.get_arrays(), "t": int(self.t_), "seed": int(self.seed_), "kind": self._kind}

    def set_state(self, state: dict, source: object = None) -> None:
        """Restore :meth:`get_state`'s output (the parameters must describe the same sheets)."""
        if not self.__sklearn_is_fitted__():
            self.initialize()
        net = self._network
        for name, want in net.state_shapes().items():
            got = np.shape(state[name])
            if tuple(got) != tuple(want):
                raise ConfigError(name, f"has shape {got}; this model's sheets need {tuple(want)}")
        net.set_arrays(state)
        self.t_ = int(state["t"])
        self.seed_ = int(state["seed"])

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        self._move_to_host(state)
        return state

    def _move_to_host(self, d: dict) -> None:
        """In the attribute dict d: the network's arrays into numpy (``_host_state``), the network
        dropped; :attr:`_network` rebuilds it on the arch in use (after unpickling, or after Taichi
        was re-initialised: :func:`cortexsim.models.persist.track_device_state`)."""
        net = d.pop("_net", None)
        if net is not None:
            d["_host_state"] = net.get_arrays()

    def __getattr__(self, name: str):
        attr = getattr(type(self), name, None)
        if isinstance(attr, property):  # the property raised AttributeError (e.g. NotFittedError): say so again
            return attr.fget(self)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
