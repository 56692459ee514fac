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
of :mod:`.gcal_geometry`'s disks.  The LGN depends on the retina alone, so a
block of iterations' LGN activity is one launch, parallel over (image, unit)
(``lgn_block``).  V1's work per unit (afferent input, a settling step,
learning) is one function each, run either as one parallel loop over units
per stage, an iteration being a compute graph of those kernels (CPU and
GPU), or, on the CPU, by :mod:`.gcal_two_core`: a block of iterations in one
launch, the sheet's rows split between two threads.  The two agree to float32
rounding (the same per-unit functions, compiled into different kernels), and
the two-thread path's result does not depend on how its threads ran (tested
bit for bit).  The settling is sparse by default (``settle_unit``): a unit
whose excitatory field holds no active unit skips that sum (it is exactly 0),
and, inhibition being <= 0, a unit that afferent and excitatory input leave
at or below threshold is 0 without its inhibitory sum; the same results as
the dense loop (``sparse=False``) up to float32 rounding.
"""

# No `from __future__ import annotations`: Taichi reads the annotations at run time.

from functools import lru_cache
from types import SimpleNamespace

import numpy as np
import taichi as ti

from .gcal_geometry import GCALGeometry, disk_rows

nd1 = ti.types.ndarray(dtype=ti.f32, ndim=1)
nd2 = ti.types.ndarray(dtype=ti.f32, ndim=2)
nd3 = ti.types.ndarray(dtype=ti.f32, ndim=3)
ni3 = ti.types.ndarray(dtype=ti.i32, ndim=3)


def _int_field(values: np.ndarray):
    f = ti.field(ti.i32, shape=max(1, values.size))
    f.from_numpy(np.ascontiguousarray(values if values.size else np.zeros(1), np.int32))
    return f


class GCALKernel:
    """Compiled GCAL kernels for one geometry.  Use :func:`make_gcal_kernel` (cached).

    ``unit``: V1's per-unit functions (afferent, settle, learn), for :mod:`.gcal_two_core`.
    """

    def __init__(self, geom: GCALGeometry, gain_control: bool, n_settle: int, sparse: bool = True):
        NL, NV = geom.n_lgn, geom.n_v1
        N = NV * NV
        self.geom, self.gain_control, self.n_units, self.n_settle = geom, gain_control, N, n_settle
        self.sparse = sparse
        Pl, Pg, Pa = geom.lgn_field.size, geom.gc_field.size, geom.aff_field.size
        Pe, Pi = geom.exc_field.size, geom.inh_field.size
        l2r, v2l = _int_field(geom.lgn_to_retina), _int_field(geom.v1_to_lgn)
        gdy, gdx = _int_field(geom.gc_field.dy), _int_field(geom.gc_field.dx)
        R = geom.n_retina
        # the retina and the gain control's first LGN state are read flat (one index per tap)
        llin = _int_field(geom.lgn_field.dy * R + geom.lgn_field.dx)
        glin = _int_field(geom.gc_field.dy * NL + geom.gc_field.dx)
        alin = _int_field(geom.aff_field.dy * NL + geom.aff_field.dx)
        self._keep = (l2r, v2l, gdy, gdx, llin, glin, alin)

        T = ti.template()
        # the LGN units that V1's afferent fields read: rows and columns used_lo .. used_lo + used_n - 1
        used_lo = int(geom.v1_to_lgn.min() + geom.aff_field.dy.min())
        used_n = int(geom.v1_to_lgn.max() + geom.aff_field.dy.max()) + 1 - used_lo
        # (make_geometry's margins keep their gain-control pools inside the sheet: no bounds test)
        pools_inside = used_lo - geom.gc_field.dy.max() >= 0 and used_lo + used_n + geom.gc_field.dy.max() <= NL

        @ti.func
        def field_dot(w: T, j, src: T, b, lin: T, P: ti.template()):
            """sum_p w[j, p] src[b + lin[p]] (1-D ``src``), in the order of the offsets (one running
            sum: these loops are bound by their loads, not by the additions' latency)."""
            s = 0.0
            for p in range(P):
                s += w[j, p] * src[b + lin[p]]
            return s

        @ti.func
        def pooled(src: T, t, r, c, gcw: T, checked: ti.template()):
            """sum_l src_l g_l(r, c) over the gain-control pool of image t (``src`` flat, (n NL NL,);
            bounds tested if ``checked``)."""
            g = 0.0
            base = (t * NL + r) * NL + c
            for p in range(Pg):
                if ti.static(checked):
                    y, x = r + gdy[p], c + gdx[p]
                    if y >= 0 and y < NL and x >= 0 and x < NL:
                        g += gcw[p] * src[base + glin[p]]
                else:
                    g += gcw[p] * src[base + glin[p]]
            return g

        @ti.func
        def gain_controlled(aff: T, on1: T, off1: T, on: T, off: T, t, r, c, gcw: T, gc_strength: ti.f32,
                            gc_k: ti.f32, checked: ti.template()):
            """eq. 2's second state at (r, c): only ON can be active where aff > 0, only OFF where aff < 0."""
            a = aff[t, r, c]
            i = (t * NL + r) * NL + c
            on[i] = 0.0
            off[i] = 0.0
            if a > 0.0:
                on[i] = a / (gc_k + gc_strength * pooled(on1, t, r, c, gcw, checked))
            elif a < 0.0:
                off[i] = -a / (gc_k + gc_strength * pooled(off1, t, r, c, gcw, checked))

        # The LGN's ON sheet is sparse (~7 % of the units V1 reads are > 0 on the CPU preset; OFF
        # is not: ~50-90 %): per image and LGN row its active columns (on_cols) and, for every
        # column, how many of them lie left of it (on_before), so that an afferent field's row
        # reads exactly its active ON units, in the dense loop's order.
        arows = disk_rows(geom.aff_field)
        Qa = arows.dy.size
        ardy, arhw, ar0 = (_int_field(a) for a in (arows.dy, arows.half_width, arows.start))
        self._keep += (ardy, arhw, ar0)

        @ti.kernel
        def lgn_block(retina: nd1, n: ti.i32, dog: nd1, gcw: nd1, aff: nd3, on1: nd1, off1: nd1, on: nd1,
                      off: nd1, on_cols: ni3, on_before: ni3, strength: ti.f32, gc_strength: ti.f32,
                      gc_k: ti.f32, full: ti.template()):
            """LGN ON/OFF activity of retina images 0 .. n-1 (module docstring, eq. 2); ``retina``,
            ``on1``, ``off1``, ``on`` and ``off`` flat, (n R R,) and (n NL NL,).  ``full``: every LGN unit (for
            inspection), else only those V1 reads, and the ON index."""
            for t, r, c in ti.ndrange(n, NL, NL):
                base = (t * R + l2r[r]) * R + l2r[c]
                s = 0.0
                for p in range(Pl):
                    s += dog[p] * retina[base + llin[p]]
                aff[t, r, c] = strength * s
            if ti.static(gain_control):
                for t, r, c in ti.ndrange(n, NL, NL):
                    on1[(t * NL + r) * NL + c] = ti.max(aff[t, r, c] / gc_k, 0.0)
                    off1[(t * NL + r) * NL + c] = ti.max(-aff[t, r, c] / gc_k, 0.0)
                # Where aff > 0 only ON can be active, where aff < 0 only OFF (the denominator is
                # positive): one of the two pools is summed per unit.
                if ti.static(full):
                    for t, r, c in ti.ndrange(n, NL, NL):
                        gain_controlled(aff, on1, off1, on, off, t, r, c, gcw, gc_strength, gc_k, True)
                else:
                    for t, r0, c0 in ti.ndrange(n, used_n, used_n):
                        gain_controlled(aff, on1, off1, on, off, t, r0 + used_lo, c0 + used_lo, gcw, gc_strength,
                                        gc_k, not pools_inside)
            else:
                for t, r, c in ti.ndrange(n, NL, NL):
                    on[(t * NL + r) * NL + c] = ti.max(aff[t, r, c], 0.0)
                    off[(t * NL + r) * NL + c] = ti.max(-aff[t, r, c], 0.0)
            if ti.static(sparse and not full):
                for t, r0 in ti.ndrange(n, used_n):
                    r = r0 + used_lo
                    k = 0
                    for c in range(used_lo, used_lo + used_n):
                        on_before[t, r, c] = k
                        if on[(t * NL + r) * NL + c] > 0.0:
                            on_cols[t, r, k] = c
                            k += 1
                    on_before[t, r, used_lo + used_n] = k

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
        def afferent_sum(j, t, on: T, off: T, on_cols: T, on_before: T, w_aff: T):
            """sum_i w_ij eta_i over unit j's ON and OFF fields (image t)."""
            cr, cc = v2l[j // NV], v2l[j % NV]
            base = (t * NL + cr) * NL + cc  # the field's centre in the flat LGN arrays
            s = 0.0
            if ti.static(sparse):
                for p in range(Pa):
                    s += w_aff[j, 1, p] * off[base + alin[p]]
                for q in range(Qa):
                    y, hw = cr + ardy[q], arhw[q]
                    p0 = ar0[q] + hw - cc
                    for k in range(on_before[t, y, cc - hw], on_before[t, y, cc + hw + 1]):
                        x = on_cols[t, y, k]
                        s += w_aff[j, 0, p0 + x] * on[(t * NL + y) * NL + x]
            else:
                for p in range(Pa):
                    s += w_aff[j, 0, p] * on[base + alin[p]] + w_aff[j, 1, p] * off[base + alin[p]]
            return s

        @ti.func
        def afferent_unit(j, t, on: T, off: T, on_cols: T, on_before: T, w_aff: T, aff_in: T, act: T,
                          theta: T, aff_strength: ti.f32):
            """Unit j's afferent input gamma_A sum w eta_LGN (image t) and its first settling state."""
            s = afferent_sum(j, t, on, off, on_cols, on_before, w_aff)
            aff_in[j] = aff_strength * s
            act[padded(j)] = ti.max(aff_strength * s - theta[j], 0.0)

        @ti.kernel
        def afferent_block(n: ti.i32, on: nd1, off: nd1, on_cols: ni3, on_before: ni3, w_aff: nd3, out: nd2,
                           aff_strength: ti.f32):
            """out[t, j] = gamma_A sum_i w_ij eta_i for images 0 .. n-1: V1's afferent response alone,
            before any settling and without the threshold (how Stevens et al. measure their maps)."""
            for t, j in ti.ndrange(n, N):
                out[t, j] = aff_strength * afferent_sum(j, t, on, off, on_cols, on_before, w_aff)

        # The sparse settling step skips the work that cannot matter, not the zero terms.  A unit
        # whose excitatory field holds no active unit has an excitatory sum of exactly 0 (every
        # term is +0), read off the rows' spans of active columns (``row_spans``: ~70 % of the
        # units on the CPU preset); and inhibition is <= 0, so only a unit that afferent and
        # excitatory input lift above threshold needs its inhibitory sum (377 of a field's 446
        # offsets on the CPU preset).  The sums that are computed run over every offset in the
        # dense loop's order: one pass per field.  (Fewer multiply-adds in short runs -- reading
        # only the active sources through a per-row index, each field row clipped to its row's
        # span, or scattering from the active sources -- measured slower: docs/architecture.md.)
        erows = disk_rows(geom.exc_field)
        Qe = erows.dy.size
        edy, ehw = _int_field(erows.dy), _int_field(erows.half_width)
        spans = ti.field(ti.i32, shape=(2, NV, 2))  # [slot, row]: first and last active column
        self._keep += (edy, ehw, spans)

        @ti.func
        def row_spans(src: T, slot, r):
            """spans[slot, r] = the first and last column of row r active in ``src`` (NV, -1: none)."""
            lo, hi = NV, -1
            row = (r + pad) * NP + pad
            for c in range(NV):
                if src[row + c] > 0.0:
                    lo = ti.min(lo, c)
                    hi = c
            spans[slot, r, 0] = lo
            spans[slot, r, 1] = hi

        @ti.func
        def excited(slot, r, c) -> ti.i32:
            """1 if the excitatory field of unit (r, c) reaches an active unit (by the rows' spans)."""
            hit = 0
            for q in range(Qe):
                rr = r + edy[q]
                if rr >= 0 and rr < NV:
                    if spans[slot, rr, 0] <= c + ehw[q] and spans[slot, rr, 1] >= c - ehw[q]:
                        hit = 1
            return hit

        @ti.func
        def settle_unit(j, slot, aff_in: T, w_exc: T, w_inh: T, src: T, dst: T, theta: T,
                        exc_strength: ti.f32, inh_strength: ti.f32):
            """One settling step of unit j, eq. 3, from ``src`` into ``dst`` (both padded); the sparse
            step reads ``src``'s row spans from ``spans[slot]``."""
            b = padded(j)
            e = 0.0
            if ti.static(sparse):
                if excited(slot, j // NV, j % NV) == 1:
                    e = field_dot(w_exc, j, src, b, elin, Pe)
            else:
                e = field_dot(w_exc, j, src, b, elin, Pe)
            x = aff_in[j] + exc_strength * e
            out = 0.0
            if ti.static(sparse):
                if x - theta[j] > 0.0:
                    out = ti.max(x + inh_strength * field_dot(w_inh, j, src, b, ilin, Pi) - theta[j], 0.0)
            else:
                out = ti.max(x + inh_strength * field_dot(w_inh, j, src, b, ilin, Pi) - theta[j], 0.0)
            dst[b] = out

        @ti.func
        def learn_unit(j, t, on: T, off: T, act: T, w_aff: T, w_inh: T, theta: T, avg: T,
                       inh_rate: T, aff_rate: ti.f32, beta: ti.f32, lam: ti.f32, mu: ti.f32):
            """Unit j's homeostatic threshold (eq. 4) and normalised Hebbian learning (eq. 5) after
            image t; ``act`` padded."""
            b = padded(j)
            a = act[b]
            m = beta * avg[j] + (1.0 - beta) * a
            avg[j] = m
            theta[j] += lam * (m - mu)
            if a > 0.0:
                base = (t * NL + v2l[j // NV]) * NL + v2l[j % NV]
                total = 0.0
                for p in range(Pa):
                    w0 = w_aff[j, 0, p] + aff_rate * a * on[base + alin[p]]
                    w1 = w_aff[j, 1, p] + aff_rate * a * off[base + alin[p]]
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
        def afferent(t: ti.i32, on: nd1, off: nd1, on_cols: ni3, on_before: ni3, w_aff: nd3, aff_in: nd1,
                     act: nd1, theta: nd1, aff_strength: ti.f32):
            for j in range(N):
                afferent_unit(j, t, on, off, on_cols, on_before, w_aff, aff_in, act, theta, aff_strength)

        @ti.kernel
        def settle(aff_in: nd1, w_exc: nd2, w_inh: nd2, src: nd1, dst: nd1, theta: nd1,
                   exc_strength: ti.f32, inh_strength: ti.f32):
            if ti.static(sparse):
                for r in range(NV):
                    row_spans(src, 0, r)
            for j in range(N):
                settle_unit(j, 0, aff_in, w_exc, w_inh, src, dst, theta, exc_strength, inh_strength)

        @ti.kernel
        def learn(t: ti.i32, on: nd1, off: nd1, act: nd1, w_aff: nd3, w_inh: nd2, theta: nd1, avg: nd1,
                  inh_rate: nd1, aff_rate: ti.f32, beta: ti.f32, lam: ti.f32, mu: ti.f32):
            for j in range(N):
                learn_unit(j, t, on, off, act, w_aff, w_inh, theta, avg, inh_rate, aff_rate, beta, lam, mu)

        self.lgn_block = lgn_block
        self.afferent_block = afferent_block
        self.unit = SimpleNamespace(afferent=afferent_unit, settle=settle_unit, learn=learn_unit, row_spans=row_spans,
                                    padded=padded)
        self._stages = (afferent, settle, learn)
        self._graphs: dict[bool, object] = {}
        self._two_core = None
        #: which of the two activity buffers holds the settled state: 0 (act_a) or 1 (act_b)
        self.final_buffer = (n_settle - 1) % 2

    def _graph(self, learn: bool):
        """One V1 iteration as a compute graph: the stages' kernels in order, dispatched from C++
        (from Python, each of the 17 launches with its ndarray arguments cost more than the
        sparse settling step itself).  Keeping the settling steps in one kernel instead (the
        16 steps unrolled) made the sparse step's compilation ~2 minutes even on a 10 x 10 sheet."""
        if learn in self._graphs:
            return self._graphs[learn]
        afferent, settle, learn_kernel = self._stages
        G = ti.graph
        nd = {n: G.Arg(G.ArgKind.NDARRAY, n, dtype, ndim=d) for n, dtype, d in ARRAY_ARGS}
        sc = {n: G.Arg(G.ArgKind.SCALAR, n, ti.f32) for n in SCALAR_ARGS}
        t = G.Arg(G.ArgKind.SCALAR, "t", ti.i32)
        acts = (nd["act_a"], nd["act_b"])
        gb = G.GraphBuilder()
        gb.dispatch(afferent, t, nd["on"], nd["off"], nd["on_cols"], nd["on_before"], nd["w_aff"], nd["aff_in"],
                    acts[0], nd["theta"], sc["aff_strength"])
        for s in range(self.n_settle - 1):
            gb.dispatch(settle, nd["aff_in"], nd["w_exc"], nd["w_inh"], acts[s % 2], acts[1 - s % 2], nd["theta"],
                        sc["exc_strength"], sc["inh_strength"])
        if learn:
            gb.dispatch(learn_kernel, t, nd["on"], nd["off"], acts[self.final_buffer], nd["w_aff"], nd["w_inh"],
                        nd["theta"], nd["avg"], nd["inh_rate"], sc["aff_rate"], sc["beta"], sc["lam"], sc["mu"])
        self._graphs[learn] = gb.compile()
        return self._graphs[learn]

    def present(self, args: dict, learn: bool) -> None:
        """V1's iteration on LGN image ``args["t"]`` (``args``: every name of ARRAY_ARGS and
        SCALAR_ARGS, and ``t``): settle, then, if ``learn``, homeostasis and learning."""
        self._graph(bool(learn)).run(args)

    def two_core(self):
        """The CPU kernel running a block of V1 iterations on two threads (:mod:`.gcal_two_core`)."""
        if self._two_core is None:
            from .gcal_two_core import TwoCoreGCAL

            self._two_core = TwoCoreGCAL(self)
        return self._two_core


#: The ndarray arguments of V1's iteration (name, dtype, ndim) and its float scalars.
ARRAY_ARGS = (("on", ti.f32, 1), ("off", ti.f32, 1), ("on_cols", ti.i32, 3), ("on_before", ti.i32, 3),
              ("w_aff", ti.f32, 3), ("w_exc", ti.f32, 2), ("w_inh", ti.f32, 2), ("aff_in", ti.f32, 1),
              ("act_a", ti.f32, 1), ("act_b", ti.f32, 1), ("theta", ti.f32, 1), ("avg", ti.f32, 1),
              ("inh_rate", ti.f32, 1))
SCALAR_ARGS = ("aff_strength", "exc_strength", "inh_strength", "aff_rate", "beta", "lam", "mu")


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
