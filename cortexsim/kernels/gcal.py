"""GCAL's iteration in Taichi: retina -> LGN ON/OFF -> V1 settling -> learning
(Stevens, Law, Antolík & Bednar 2013, J. Neurosci. 33:15747, Methods).

LGN (unit j, ON sheet; OFF uses -DoG).  The centre-surround field is a
difference of two L1-normalised Gaussians (sigma_c, sigma_s), so it sums to 0
and a uniform retina gives no LGN response.  With contrast-gain control the
LGN settles twice, as Topographica's tsettle = 2 (only the second state is
sent on to V1):

    eta_j^(1) = [ gamma_O sum_i Psi_i w_ij / k ]^+
    eta_j     = [ gamma_O sum_i Psi_i w_ij / (k + gamma_S sum_l eta_l^(1) g_lj) ]^+      (Stevens et al. eq. 2)

with g an L1-normalised Gaussian (sigma_S); without gain control (the L
model) eta_j = [gamma_O sum_i Psi_i w_ij]^+.

V1 (unit j).  Activity starts at 0 each iteration and settles for T steps,

    eta_j(s) = [ sum_p gamma_p sum_i eta_i(s-1) w_ij,p  -  theta_j ]^+                  (eq. 3)

over the projections p: afferent from ON and OFF (gamma_A, its input
constant during settling), lateral excitatory (gamma_E) and lateral
inhibitory (gamma_I < 0).  After settling, the homeostatic threshold

    abar_j <- beta abar_j + (1 - beta) eta_j ,   theta_j <- theta_j + lambda (abar_j - mu)   (eq. 4)

and the Hebbian rule with divisive (L1) normalisation per connection field,
ON and OFF jointly,

    w_ij,p <- (w_ij,p + alpha eta_i eta_j) / sum_k (w_kj,p + alpha eta_k eta_j)         (eq. 5)

where alpha is the projection's learning rate divided by the number of
connections in the field (Topographica's per-unit rate).  A unit with no
activity leaves its fields unchanged (the increment is 0 and the field's
sum is already 1), so only the active units do any learning work.

Layout: weights are dense per-unit patches, (unit, offset) with the offsets
of :mod:`.gcal_geometry`'s disks; every kernel is one parallel loop over
units (LGN or V1), CPU and GPU alike.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache

import numpy as np
import taichi as ti

from .gcal_geometry import GCALGeometry

nd1 = ti.types.ndarray(dtype=ti.f32, ndim=1)
nd2 = ti.types.ndarray(dtype=ti.f32, ndim=2)
nd3 = ti.types.ndarray(dtype=ti.f32, ndim=3)


def _int_field(values: np.ndarray):
    f = ti.field(ti.i32, shape=max(1, values.size))
    f.from_numpy(np.ascontiguousarray(values if values.size else np.zeros(1), np.int32))
    return f


class GCALKernel:
    """Compiled GCAL kernels for one geometry.  Use :func:`make_gcal_kernel` (cached)."""

    def __init__(self, geom: GCALGeometry, gain_control: bool, n_settle: int):
        NL, NV = geom.n_lgn, geom.n_v1
        N = NV * NV
        self.geom, self.gain_control, self.n_units, self.n_settle = geom, gain_control, N, n_settle
        Pl, Pg, Pa = geom.lgn_field.size, geom.gc_field.size, geom.aff_field.size
        Pe, Pi = geom.exc_field.size, geom.inh_field.size
        l2r, v2l = _int_field(geom.lgn_to_retina), _int_field(geom.v1_to_lgn)
        ldy, ldx = _int_field(geom.lgn_field.dy), _int_field(geom.lgn_field.dx)
        gdy, gdx = _int_field(geom.gc_field.dy), _int_field(geom.gc_field.dx)
        ady, adx = _int_field(geom.aff_field.dy), _int_field(geom.aff_field.dx)
        self._keep = (l2r, v2l, ldy, ldx, gdy, gdx, ady, adx)

        T = ti.template()

        @ti.func
        def lgn_stage(retina: T, t: ti.i32, dog: T, gcw: T, aff: T, on1: T, off1: T, on: T, off: T,
                      strength: ti.f32, gc_strength: ti.f32, gc_k: ti.f32):
            """LGN ON/OFF activity for retina image t (module docstring, eq. 2)."""
            for r, c in ti.ndrange(NL, NL):
                rr, rc = l2r[r], l2r[c]
                s = 0.0
                for p in range(Pl):
                    s += dog[p] * retina[t, rr + ldy[p], rc + ldx[p]]
                aff[r, c] = strength * s
            if ti.static(gain_control):
                for r, c in ti.ndrange(NL, NL):
                    on1[r, c] = ti.max(aff[r, c] / gc_k, 0.0)
                    off1[r, c] = ti.max(-aff[r, c] / gc_k, 0.0)
                for r, c in ti.ndrange(NL, NL):
                    g_on = 0.0
                    g_off = 0.0
                    for p in range(Pg):
                        y, x = r + gdy[p], c + gdx[p]
                        if y >= 0 and y < NL and x >= 0 and x < NL:
                            g_on += gcw[p] * on1[y, x]
                            g_off += gcw[p] * off1[y, x]
                    on[r, c] = ti.max(aff[r, c] / (gc_k + gc_strength * g_on), 0.0)
                    off[r, c] = ti.max(-aff[r, c] / (gc_k + gc_strength * g_off), 0.0)
            else:
                for r, c in ti.ndrange(NL, NL):
                    on[r, c] = ti.max(aff[r, c], 0.0)
                    off[r, c] = ti.max(-aff[r, c], 0.0)

        # V1 activity lives in a zero-bordered (NV + 2 pad)^2 buffer: a lateral offset is then one
        # linear index step, with no bounds test (measured ~2x faster), and the weights of offsets
        # outside the sheet are 0 and stay 0 under eq. 5 (their presynaptic activity is 0).
        pad = max(int(np.abs(geom.exc_field.dy).max()), int(np.abs(geom.inh_field.dy).max()))
        NP = NV + 2 * pad
        self.pad, self.padded_side = pad, NP
        elin = _int_field(geom.exc_field.dy * NP + geom.exc_field.dx)
        ilin = _int_field(geom.inh_field.dy * NP + geom.inh_field.dx)
        self._keep += (elin, ilin)

        @ti.func
        def padded(j):
            return (j // NV + pad) * NP + j % NV + pad

        @ti.func
        def afferent_stage(on: T, off: T, w_aff: T, aff_in: T, act: T, theta: T, aff_strength: ti.f32):
            """Afferent input gamma_A sum w eta_LGN; the first settling step (no lateral input yet)."""
            for j in range(N):
                cr, cc = v2l[j // NV], v2l[j % NV]
                s = 0.0
                for p in range(Pa):
                    y, x = cr + ady[p], cc + adx[p]
                    s += w_aff[j, 0, p] * on[y, x] + w_aff[j, 1, p] * off[y, x]
                aff_in[j] = aff_strength * s
                act[padded(j)] = ti.max(aff_strength * s - theta[j], 0.0)

        @ti.func
        def settle_stage(aff_in: T, w_exc: T, w_inh: T, src: T, dst: T, theta: T,
                         exc_strength: ti.f32, inh_strength: ti.f32):
            """One settling step, eq. 3, from ``src`` into ``dst`` (both padded)."""
            for j in range(N):
                b = padded(j)
                e = 0.0
                for p in range(Pe):
                    e += w_exc[j, p] * src[b + elin[p]]
                h = 0.0
                for p in range(Pi):
                    h += w_inh[j, p] * src[b + ilin[p]]
                dst[b] = ti.max(aff_in[j] + exc_strength * e + inh_strength * h - theta[j], 0.0)

        @ti.func
        def learn_stage(on: T, off: T, act: T, w_aff: T, w_inh: T, theta: T, avg: T,
                        inh_rate: T, aff_rate: ti.f32, beta: ti.f32, lam: ti.f32, mu: ti.f32):
            """Homeostatic threshold (eq. 4) and normalised Hebbian learning (eq. 5); ``act`` padded."""
            for j in range(N):
                b = padded(j)
                a = act[b]
                m = beta * avg[j] + (1.0 - beta) * a
                avg[j] = m
                theta[j] += lam * (m - mu)
                if a > 0.0:
                    cr, cc = v2l[j // NV], v2l[j % NV]
                    total = 0.0
                    for p in range(Pa):
                        y, x = cr + ady[p], cc + adx[p]
                        w0 = w_aff[j, 0, p] + aff_rate * a * on[y, x]
                        w1 = w_aff[j, 1, p] + aff_rate * a * off[y, x]
                        w_aff[j, 0, p] = w0
                        w_aff[j, 1, p] = w1
                        total += w0 + w1
                    inv = 1.0 / total
                    for p in range(Pa):
                        w_aff[j, 0, p] *= inv
                        w_aff[j, 1, p] *= inv
                    rate = inh_rate[j] * a
                    total = 0.0
                    for p in range(Pi):
                        w = w_inh[j, p] + rate * act[b + ilin[p]]
                        w_inh[j, p] = w
                        total += w
                    inv = 1.0 / total
                    for p in range(Pi):
                        w_inh[j, p] *= inv

        @ti.kernel
        def lgn(retina: nd3, t: ti.i32, dog: nd1, gcw: nd1, aff: nd2, on1: nd2, off1: nd2,
                on: nd2, off: nd2, strength: ti.f32, gc_strength: ti.f32, gc_k: ti.f32):
            """LGN activity alone (for inspection and tests)."""
            lgn_stage(retina, t, dog, gcw, aff, on1, off1, on, off, strength, gc_strength, gc_k)

        def make_present(learn: bool):
            # One launch per iteration: every stage is a top-level parallel loop of the same kernel,
            # the settling steps unrolled (a launch per step cost ~20 launches per iteration).
            @ti.kernel
            def present(retina: nd3, t: ti.i32, dog: nd1, gcw: nd1, aff: nd2, on1: nd2, off1: nd2,
                        on: nd2, off: nd2, w_aff: nd3, w_exc: nd2, w_inh: nd2, aff_in: nd1,
                        act_a: nd1, act_b: nd1, theta: nd1, avg: nd1, inh_rate: nd1,
                        lgn_strength: ti.f32, gc_strength: ti.f32, gc_k: ti.f32, aff_strength: ti.f32,
                        exc_strength: ti.f32, inh_strength: ti.f32, aff_rate: ti.f32, beta: ti.f32,
                        lam: ti.f32, mu: ti.f32):
                lgn_stage(retina, t, dog, gcw, aff, on1, off1, on, off, lgn_strength, gc_strength, gc_k)
                afferent_stage(on, off, w_aff, aff_in, act_a, theta, aff_strength)
                for s in ti.static(range(n_settle - 1)):
                    if ti.static(s % 2 == 0):
                        settle_stage(aff_in, w_exc, w_inh, act_a, act_b, theta, exc_strength, inh_strength)
                    else:
                        settle_stage(aff_in, w_exc, w_inh, act_b, act_a, theta, exc_strength, inh_strength)
                if ti.static(learn):
                    if ti.static(n_settle % 2 == 1):
                        learn_stage(on, off, act_a, w_aff, w_inh, theta, avg, inh_rate, aff_rate, beta, lam, mu)
                    else:
                        learn_stage(on, off, act_b, w_aff, w_inh, theta, avg, inh_rate, aff_rate, beta, lam, mu)
            return present

        self.lgn = lgn
        self.train = make_present(True)
        self.respond = make_present(False)
        #: which of the two activity buffers holds the settled state: 0 (act_a) or 1 (act_b)
        self.final_buffer = (n_settle - 1) % 2


@lru_cache(maxsize=16)
def _cached(key: tuple, gain_control: bool, n_settle: int, geom_holder: tuple) -> GCALKernel:
    return GCALKernel(geom_holder[0], gain_control, n_settle)


def make_gcal_kernel(geom: GCALGeometry, gain_control: bool, n_settle: int) -> GCALKernel:
    """The compiled kernels for ``geom`` and ``n_settle`` settling steps (cached by the geometry's
    shape and offsets)."""
    return _cached(geom.key(), bool(gain_control), int(n_settle), _Holder(geom))


class _Holder(tuple):
    """Carries the geometry past lru_cache without hashing its arrays (the key does that)."""

    def __new__(cls, geom: GCALGeometry):
        return super().__new__(cls, (geom,))

    def __hash__(self) -> int:
        return 0

    def __eq__(self, other) -> bool:
        return isinstance(other, _Holder)


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(_cached.cache_clear)
