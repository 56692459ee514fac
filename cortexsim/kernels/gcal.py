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
of :mod:`.gcal_geometry`'s disks; every stage is one parallel loop over
units (LGN or V1), CPU and GPU alike, and an iteration is one compute graph
of the stages' kernels.  The settling is sparse by default: after the
threshold most V1 units are exactly 0, so each step reads only the active
sources (row by row, in the dense loop's order) and skips the sums that
cannot lift a unit above threshold (see ``sparse_settle_stage``); the same
results as the dense loop (``sparse=False``) up to float32 rounding.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache

import numpy as np
import taichi as ti

from .gcal_geometry import GCALGeometry, disk_rows

nd1 = ti.types.ndarray(dtype=ti.f32, ndim=1)
nd2 = ti.types.ndarray(dtype=ti.f32, ndim=2)
nd3 = ti.types.ndarray(dtype=ti.f32, ndim=3)


def _int_field(values: np.ndarray):
    f = ti.field(ti.i32, shape=max(1, values.size))
    f.from_numpy(np.ascontiguousarray(values if values.size else np.zeros(1), np.int32))
    return f


class GCALKernel:
    """Compiled GCAL kernels for one geometry.  Use :func:`make_gcal_kernel` (cached)."""

    def __init__(self, geom: GCALGeometry, gain_control: bool, n_settle: int, sparse: bool = True):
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
        # On the CPU a parallel loop costs a thread-pool round trip (much more than a few thousand
        # additions, and far more on a loaded machine): the small loops run on the launching thread.
        serial_small = ti.lang.impl.current_cfg().arch in (ti.x64, ti.arm64)
        # the LGN units that V1's afferent fields read: rows and columns used_lo .. used_lo + used_n - 1
        used_lo = int(geom.v1_to_lgn.min() + geom.aff_field.dy.min())
        used_n = int(geom.v1_to_lgn.max() + geom.aff_field.dy.max()) + 1 - used_lo
        # (make_geometry's margins keep their gain-control pools inside the sheet: no bounds test)
        pools_inside = used_lo - geom.gc_field.dy.max() >= 0 and used_lo + used_n + geom.gc_field.dy.max() <= NL

        @ti.func
        def pooled(src: T, r, c, gcw: T, checked: ti.template()):
            """sum_l src_l g_l(r, c) over the gain-control pool (bounds tested if ``checked``)."""
            g = 0.0
            for p in range(Pg):
                y, x = r + gdy[p], c + gdx[p]
                if ti.static(checked):
                    if y >= 0 and y < NL and x >= 0 and x < NL:
                        g += gcw[p] * src[y, x]
                else:
                    g += gcw[p] * src[y, x]
            return g

        @ti.func
        def gain_controlled(aff: T, on1: T, off1: T, on: T, off: T, r, c, gcw: T, gc_strength: ti.f32,
                            gc_k: ti.f32, checked: ti.template()):
            """eq. 2's second state at (r, c): only ON can be active where aff > 0, only OFF where aff < 0."""
            a = aff[r, c]
            on[r, c] = 0.0
            off[r, c] = 0.0
            if a > 0.0:
                on[r, c] = a / (gc_k + gc_strength * pooled(on1, r, c, gcw, checked))
            elif a < 0.0:
                off[r, c] = -a / (gc_k + gc_strength * pooled(off1, r, c, gcw, checked))

        @ti.func
        def lgn_stage(retina: T, t: ti.i32, dog: T, gcw: T, aff: T, on1: T, off1: T, on: T, off: T,
                      strength: ti.f32, gc_strength: ti.f32, gc_k: ti.f32, used_only: ti.template()):
            """LGN ON/OFF activity for retina image t (module docstring, eq. 2)."""
            for r, c in ti.ndrange(NL, NL):
                rr, rc = l2r[r], l2r[c]
                s = 0.0
                for p in range(Pl):
                    s += dog[p] * retina[t, rr + ldy[p], rc + ldx[p]]
                aff[r, c] = strength * s
            if ti.static(gain_control):
                ti.loop_config(serialize=serial_small)
                for r, c in ti.ndrange(NL, NL):
                    on1[r, c] = ti.max(aff[r, c] / gc_k, 0.0)
                    off1[r, c] = ti.max(-aff[r, c] / gc_k, 0.0)
                # Where aff > 0 only ON can be active, where aff < 0 only OFF (the denominator is
                # positive): one of the two pools is summed per unit.  With ``used_only`` only the
                # LGN units V1 reads are computed (on the CPU preset 37^2 of 49^2).
                if ti.static(used_only):
                    for r0, c0 in ti.ndrange(used_n, used_n):
                        gain_controlled(aff, on1, off1, on, off, r0 + used_lo, c0 + used_lo, gcw, gc_strength, gc_k,
                                        not pools_inside)
                else:
                    for r, c in ti.ndrange(NL, NL):
                        gain_controlled(aff, on1, off1, on, off, r, c, gcw, gc_strength, gc_k, True)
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

        # The LGN's ON sheet is sparse too (~7 % of the units V1 reads are > 0 on the CPU preset; OFF
        # is not: ~90 %): per LGN row its active columns, read as the lateral fields' (below).
        arows = disk_rows(geom.aff_field)
        Qa = arows.dy.size
        ardy, arhw, ar0 = (_int_field(a) for a in (arows.dy, arows.half_width, arows.start))
        on_cols = ti.field(ti.i32, shape=(NL, NL))
        on_before = ti.field(ti.i32, shape=(NL, NL + 1))
        self._keep += (ardy, arhw, ar0, on_cols, on_before)

        @ti.func
        def index_on(on: T):
            ti.loop_config(serialize=serial_small)
            for r0 in range(used_n):
                r = r0 + used_lo
                k = 0
                for c in range(used_lo, used_lo + used_n):
                    on_before[r, c] = k
                    if on[r, c] > 0.0:
                        on_cols[r, k] = c
                        k += 1
                on_before[r, used_lo + used_n] = k

        @ti.func
        def afferent_stage(on: T, off: T, w_aff: T, aff_in: T, act: T, theta: T, aff_strength: ti.f32):
            """Afferent input gamma_A sum w eta_LGN; the first settling step (no lateral input yet)."""
            if ti.static(sparse):
                index_on(on)
            for j in range(N):
                cr, cc = v2l[j // NV], v2l[j % NV]
                s = 0.0
                if ti.static(sparse):
                    for p in range(Pa):
                        s += w_aff[j, 1, p] * off[cr + ady[p], cc + adx[p]]
                    for q in range(Qa):
                        y, hw = cr + ardy[q], arhw[q]
                        p0 = ar0[q] + hw - cc
                        for k in range(on_before[y, cc - hw], on_before[y, cc + hw + 1]):
                            x = on_cols[y, k]
                            s += w_aff[j, 0, p0 + x] * on[y, x]
                else:
                    for p in range(Pa):
                        y, x = cr + ady[p], cc + adx[p]
                        s += w_aff[j, 0, p] * on[y, x] + w_aff[j, 1, p] * off[y, x]
                aff_in[j] = aff_strength * s
                act[padded(j)] = ti.max(aff_strength * s - theta[j], 0.0)

        @ti.func
        def dense_settle_stage(aff_in: T, w_exc: T, w_inh: T, src: T, dst: T, theta: T,
                               exc_strength: ti.f32, inh_strength: ti.f32, exc_bound: ti.f32):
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

        # The sparse settling step: per V1 row, the ascending columns whose activity is > 0 and, for
        # every column c, how many of them lie left of c, so that one row of a lateral field reads
        # exactly its active sources, in the dense loop's order (the sums are the same).
        erows, irows = disk_rows(geom.exc_field), disk_rows(geom.inh_field)
        Qe, Qi = erows.dy.size, irows.dy.size
        edy, ehw, e0 = (_int_field(a) for a in (erows.dy, erows.half_width, erows.start))
        idy, ihw, i0 = (_int_field(a) for a in (irows.dy, irows.half_width, irows.start))
        active_cols = ti.field(ti.i32, shape=(NV, NV))
        active_before = ti.field(ti.i32, shape=(NV, NV + 1))
        self._keep += (edy, ehw, e0, idy, ihw, i0, active_cols, active_before)

        row_max = ti.field(ti.f32, shape=NV)
        self._keep += (row_max,)

        @ti.func
        def index_active(src: T):
            ti.loop_config(serialize=serial_small)
            for r in range(NV):
                k = 0
                m = 0.0
                for c in range(NV):
                    active_before[r, c] = k
                    v = src[(r + pad) * NP + c + pad]
                    if v > 0.0:
                        active_cols[r, k] = c
                        k += 1
                        m = ti.max(m, v)
                active_before[r, NV] = k
                row_max[r] = m

        @ti.func
        def active_sum(w: T, j, r, c, src: T, rdy: T, rhw: T, r0: T, Q: ti.template()):
            """sum_p w[j, p] src[(r, c) + offset p] over the field's offsets whose source is active."""
            s = 0.0
            for q in range(Q):
                rr = r + rdy[q]
                if rr >= 0 and rr < NV:
                    hw = rhw[q]
                    p0 = r0[q] + hw - c  # offset index of column cc: p0 + cc
                    row = (rr + pad) * NP + pad
                    for k in range(active_before[rr, ti.max(c - hw, 0)], active_before[rr, ti.min(c + hw, NV - 1) + 1]):
                        cc = active_cols[rr, k]
                        s += w[j, p0 + cc] * src[row + cc]
            return s

        @ti.func
        def sparse_settle_stage(aff_in: T, w_exc: T, w_inh: T, src: T, dst: T, theta: T,
                                exc_strength: ti.f32, inh_strength: ti.f32, exc_bound: ti.f32):
            """eq. 3 as dense_settle_stage, reading only active sources.  Inhibition is <= 0, so a unit
            that excitation alone leaves at or below threshold is 0 without its inhibitory sum; and
            ``exc_bound`` >= gamma_E sum_p |w_exc[j, p]| (rounding included) bounds the excitation by
            exc_bound times the largest activity in the field's rows, so a unit that even that bound
            leaves at or below threshold is 0 without either sum (the same results as computing them)."""
            index_active(src)
            for j in range(N):
                r, c = j // NV, j % NV
                m = 0.0
                for q in range(Qe):
                    rr = r + edy[q]
                    if rr >= 0 and rr < NV:
                        m = ti.max(m, row_max[rr])
                out = 0.0
                if aff_in[j] + exc_bound * m > theta[j]:
                    x = aff_in[j] + exc_strength * active_sum(w_exc, j, r, c, src, edy, ehw, e0, Qe)
                    if x - theta[j] > 0.0:
                        h = active_sum(w_inh, j, r, c, src, idy, ihw, i0, Qi)
                        out = ti.max(x + inh_strength * h - theta[j], 0.0)
                dst[padded(j)] = out

        settle_stage = sparse_settle_stage if sparse else dense_settle_stage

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
            lgn_stage(retina, t, dog, gcw, aff, on1, off1, on, off, strength, gc_strength, gc_k, False)

        @ti.kernel
        def drive(retina: nd3, t: ti.i32, dog: nd1, gcw: nd1, aff: nd2, on1: nd2, off1: nd2,
                  on: nd2, off: nd2, w_aff: nd3, aff_in: nd1, act: nd1, theta: nd1,
                  lgn_strength: ti.f32, gc_strength: ti.f32, gc_k: ti.f32, aff_strength: ti.f32):
            """LGN, V1's afferent input and the first settling step."""
            lgn_stage(retina, t, dog, gcw, aff, on1, off1, on, off, lgn_strength, gc_strength, gc_k, True)
            afferent_stage(on, off, w_aff, aff_in, act, theta, aff_strength)

        @ti.kernel
        def settle(aff_in: nd1, w_exc: nd2, w_inh: nd2, src: nd1, dst: nd1, theta: nd1,
                   exc_strength: ti.f32, inh_strength: ti.f32, exc_bound: ti.f32):
            """One settling step, ``src`` -> ``dst``."""
            settle_stage(aff_in, w_exc, w_inh, src, dst, theta, exc_strength, inh_strength, exc_bound)

        @ti.kernel
        def learn(on: nd2, off: nd2, act: nd1, w_aff: nd3, w_inh: nd2, theta: nd1, avg: nd1,
                  inh_rate: nd1, aff_rate: ti.f32, beta: ti.f32, lam: ti.f32, mu: ti.f32):
            learn_stage(on, off, act, w_aff, w_inh, theta, avg, inh_rate, aff_rate, beta, lam, mu)

        self.lgn = lgn
        self._stages = (drive, settle, learn)
        self._graphs: dict[bool, object] = {}
        #: which of the two activity buffers holds the settled state: 0 (act_a) or 1 (act_b)
        self.final_buffer = (n_settle - 1) % 2

    def _graph(self, learn: bool):
        """One iteration as a compute graph: the stages' kernels in order, dispatched from C++
        (from Python, each of the 17 launches with its ndarray arguments cost more than the
        sparse settling step itself).  Keeping the settling steps in one kernel instead (the
        16 steps unrolled) made the sparse step's compilation ~2 minutes even on a 10 x 10 sheet."""
        if learn in self._graphs:
            return self._graphs[learn]
        import taichi as ti

        drive, settle, learn_kernel = self._stages
        G = ti.graph
        nd = {n: G.Arg(G.ArgKind.NDARRAY, n, ti.f32, ndim=d) for n, d in ARRAY_ARGS}
        sc = {n: G.Arg(G.ArgKind.SCALAR, n, ti.f32) for n in SCALAR_ARGS}
        t = G.Arg(G.ArgKind.SCALAR, "t", ti.i32)
        acts = (nd["act_a"], nd["act_b"])
        gb = G.GraphBuilder()
        gb.dispatch(drive, nd["retina"], t, nd["dog"], nd["gcw"], nd["aff"], nd["on1"], nd["off1"], nd["on"],
                    nd["off"], nd["w_aff"], nd["aff_in"], acts[0], nd["theta"], sc["lgn_strength"],
                    sc["gc_strength"], sc["gc_k"], sc["aff_strength"])
        for s in range(self.n_settle - 1):
            gb.dispatch(settle, nd["aff_in"], nd["w_exc"], nd["w_inh"], acts[s % 2], acts[1 - s % 2], nd["theta"],
                        sc["exc_strength"], sc["inh_strength"], sc["exc_bound"])
        if learn:
            gb.dispatch(learn_kernel, nd["on"], nd["off"], acts[self.final_buffer], nd["w_aff"], nd["w_inh"],
                        nd["theta"], nd["avg"], nd["inh_rate"], sc["aff_rate"], sc["beta"], sc["lam"], sc["mu"])
        self._graphs[learn] = gb.compile()
        return self._graphs[learn]

    def present(self, args: dict, learn: bool) -> None:
        """One iteration on ``args`` (every name of ARRAY_ARGS and SCALAR_ARGS, and ``t``, the
        retina image's index): settle, then, if ``learn``, homeostasis and learning."""
        self._graph(bool(learn)).run(args)


#: The ndarray arguments of an iteration (name, ndim) and its float scalars.
ARRAY_ARGS = (("retina", 3), ("dog", 1), ("gcw", 1), ("aff", 2), ("on1", 2), ("off1", 2), ("on", 2), ("off", 2),
              ("w_aff", 3), ("w_exc", 2), ("w_inh", 2), ("aff_in", 1), ("act_a", 1), ("act_b", 1),
              ("theta", 1), ("avg", 1), ("inh_rate", 1))
SCALAR_ARGS = ("lgn_strength", "gc_strength", "gc_k", "aff_strength", "exc_strength", "inh_strength",
               "exc_bound", "aff_rate", "beta", "lam", "mu")


@lru_cache(maxsize=16)
def _cached(key: tuple, gain_control: bool, n_settle: int, sparse: bool, geom_holder: tuple) -> GCALKernel:
    return GCALKernel(geom_holder[0], gain_control, n_settle, sparse)


def make_gcal_kernel(geom: GCALGeometry, gain_control: bool, n_settle: int, sparse: bool = True) -> GCALKernel:
    """The compiled kernels for ``geom`` and ``n_settle`` settling steps (cached by the geometry's
    shape and offsets); ``sparse``: the settling reads only active units (else every connection)."""
    return _cached(geom.key(), bool(gain_control), int(n_settle), bool(sparse), _Holder(geom))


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
