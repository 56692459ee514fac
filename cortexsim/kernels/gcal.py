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

Layout: each unit's weights of a field are a zero-padded square patch
(:class:`.gcal_geometry.PatchLayout`: the disk's rows, each padded to a
multiple of 8 slots), in flat arrays, so that a field sum is a few
contiguous runs that the compiler vectorises; the host converts to one
weight per disk offset (``GCALNetwork.get_arrays``).  The LGN depends on the
retina alone, so a block of iterations' LGN activity is one launch, parallel
over (image, unit) (``lgn_block``).  V1's work per unit (afferent input, a settling step,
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

from .gcal_geometry import GCALGeometry, disk_rows, patch_layout

nd1 = ti.types.ndarray(dtype=ti.f32, ndim=1)
nd2 = ti.types.ndarray(dtype=ti.f32, ndim=2)
nd3 = ti.types.ndarray(dtype=ti.f32, ndim=3)


def _int_field(values: np.ndarray):
    f = ti.field(ti.i32, shape=max(1, values.size))
    f.from_numpy(np.ascontiguousarray(values if values.size else np.zeros(1), np.int32))
    return f


class GCALKernel:
    """Compiled GCAL kernels for one geometry.  Use :func:`make_gcal_kernel` (cached).

    ``unit``: V1's per-unit functions (afferent, settle, learn), for :mod:`.gcal_two_core`.
    ``patches``: the weight layout of each field (:class:`.gcal_geometry.PatchLayout`), by name
    ("lgn", "gc", "aff", "exc", "inh"); the device arrays hold weights in it.
    """

    def __init__(self, geom: GCALGeometry, gain_control: bool, n_settle: int, sparse: bool = True):
        NL, NV, R = geom.n_lgn, geom.n_v1, geom.n_retina
        N = NV * NV
        self.geom, self.gain_control, self.n_units, self.n_settle = geom, gain_control, N, n_settle
        self.sparse = sparse
        self.patches = {name: patch_layout(getattr(geom, f"{name}_field")) for name in ("lgn", "gc", "aff", "exc", "inh")}
        lp, gp, ap, ep, ip = (self.patches[k] for k in ("lgn", "gc", "aff", "exc", "inh"))
        #: how far past a source array's last element a patch row may read (its slack: finite values)
        self.overhang = max(p.overhang for p in self.patches.values())
        Pg, Pa = geom.gc_field.size, geom.aff_field.size
        l2r, v2l = _int_field(geom.lgn_to_retina), _int_field(geom.v1_to_lgn)
        gdy, gdx, gslot = _int_field(geom.gc_field.dy), _int_field(geom.gc_field.dx), _int_field(gp.slot)
        glin = _int_field(geom.gc_field.dy * NL + geom.gc_field.dx)
        self._keep = (l2r, v2l, gdy, gdx, gslot, glin)

        T = ti.template()
        T_MAX = MAX_IMAGES - 1  # the last image of a block
        # the LGN units that V1's afferent fields read: rows and columns used_lo .. used_lo + used_n - 1
        used_lo = int(geom.v1_to_lgn.min() + geom.aff_field.dy.min())
        used_n = int(geom.v1_to_lgn.max() + geom.aff_field.dy.max()) + 1 - used_lo
        hg = gp.half
        # (make_geometry's margins keep their gain-control pools inside the sheet: no bounds test)
        pools_inside = used_lo - hg >= 0 and used_lo + used_n + hg <= NL

        @ti.func
        def field_dot(w: T, wb, src: T, b0, stride, rows: ti.template(), width: ti.template()):
            """sum over the patch of w[wb + k] src[b0 + q stride + x] (k = q width + x; both flat): one
            running sum over contiguous runs, which the compiler vectorises (it does not with a 2-D
            ndarray's index, measured)."""
            s = 0.0
            for q in range(rows):
                for x in range(width):
                    s += w[wb + q * width + x] * src[b0 + q * stride + x]
            return s

        @ti.func
        def pooled(src: T, t, r, c, gcw: T, checked: ti.template()):
            """sum_l src_l g_l(r, c) over the gain-control pool of image t (``src`` flat, (n NL NL,);
            the pool's edge tested if ``checked``)."""
            g = 0.0
            base = (ti.min(t, T_MAX) * NL + r) * NL + c
            inside = True
            if ti.static(checked):
                inside = r >= hg and r + hg < NL and c >= hg and c + hg < NL
            if inside:
                g = field_dot(gcw, 0, src, base - hg * NL - hg, NL, gp.rows, gp.width)
            else:
                for p in range(Pg):
                    y, x = r + gdy[p], c + gdx[p]
                    if y >= 0 and y < NL and x >= 0 and x < NL:
                        g += gcw[gslot[p]] * src[base + glin[p]]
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

        hl = lp.half

        @ti.kernel
        def lgn_block(retina: nd1, n: ti.i32, dog: nd1, gcw: nd1, aff: nd3, on1: nd1, off1: nd1, on: nd1,
                      off: nd1, strength: ti.f32, gc_strength: ti.f32, gc_k: ti.f32, full: ti.template()):
            """LGN ON/OFF activity of retina images 0 .. n-1 (module docstring, eq. 2); ``retina``,
            ``on1``, ``off1``, ``on`` and ``off`` flat, (n R R,) and (n NL NL,), each with
            ``overhang`` elements of slack; ``dog`` and ``gcw`` in their patch layouts.  ``full``:
            every LGN unit (for inspection), else only those V1 reads."""
            for t0, r, c in ti.ndrange(n, NL, NL):
                t = ti.min(ti.max(t0, 0), T_MAX)  # (no-ops: the bounds let the compiler vectorise, see unit_index)
                b0 = (t * R + ti.min(ti.max(l2r[r], 0), R - 1) - hl) * R + ti.min(ti.max(l2r[c], 0), R - 1) - hl
                aff[t, r, c] = strength * field_dot(dog, 0, retina, b0, R, lp.rows, lp.width)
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

        # V1 activity lives in a zero-bordered buffer, NP x NP with the sheet at (pad, pad): a lateral
        # offset is then one linear index step, with no bounds test (measured ~2x faster), and the
        # weights of offsets outside the sheet are 0 and stay 0 under eq. 5 (their presynaptic
        # activity is 0).  The right and bottom borders also hold the patches' overhang.
        pad = max(ep.half, ip.half)
        NP = NV + pad + max(ep.half + ep.overhang, ip.half + ip.overhang)
        self.pad, self.padded_side = pad, NP
        Pi = geom.inh_field.size
        h_exc, h_inh, h_aff = ep.half, ip.half, ap.half
        Sa, Se, Si = ap.size, ep.size, ip.size

        @ti.func
        def unit_index(j):
            """j, clamped to 0 .. N - 1 (a no-op): with the bounds known the compiler proves a
            patch row's addresses consecutive and vectorises the field sums; with j from the
            two-thread kernel's row loop it did not (measured: no vector code at all)."""
            return ti.min(ti.max(j, 0), N - 1)

        @ti.func
        def padded(j):
            return (j // NV + pad) * NP + j % NV + pad

        @ti.func
        def afferent_sum(j0, t0, on: T, off: T, w_aff: T):
            """sum_i w_ij eta_i over unit j's ON and OFF fields (image t); ``w_aff`` flat: unit j's ON
            patch from 2 j Sa, its OFF patch next."""
            j = unit_index(j0)
            # (clamped, no-ops: bounds the compiler needs to vectorise, as unit_index's)
            t = ti.min(ti.max(t0, 0), T_MAX)
            cr, cc = ti.min(ti.max(v2l[j // NV], 0), NL - 1), ti.min(ti.max(v2l[j % NV], 0), NL - 1)
            b0 = (t * NL + cr - h_aff) * NL + cc - h_aff
            # ON and OFF as two sums (one fused loop did not vectorise, measured)
            return (field_dot(w_aff, 2 * j * Sa, on, b0, NL, ap.rows, ap.width)
                    + field_dot(w_aff, (2 * j + 1) * Sa, off, b0, NL, ap.rows, ap.width))

        @ti.func
        def afferent_unit(j, t, on: T, off: T, w_aff: T, aff_in: T, act: T, theta: T, aff_strength: ti.f32):
            """Unit j's afferent input gamma_A sum w eta_LGN (image t) and its first settling state."""
            s = afferent_sum(j, t, on, off, w_aff)
            aff_in[j] = aff_strength * s
            first = ti.max(aff_strength * s - theta[j], 0.0)
            act[padded(j)] = first
            return first

        @ti.kernel
        def afferent_block(n: ti.i32, on: nd1, off: nd1, w_aff: nd1, out: nd2, aff_strength: ti.f32):
            """out[t, j] = gamma_A sum_i w_ij eta_i for images 0 .. n-1: V1's afferent response alone,
            before any settling and without the threshold (how Stevens et al. measure their maps)."""
            for t, j in ti.ndrange(n, N):
                out[t, j] = aff_strength * afferent_sum(j, t, on, off, w_aff)

        # The sparse settling step skips the work that cannot matter, not the zero terms.  A unit
        # whose excitatory field holds no active unit has an excitatory sum of exactly 0 (every
        # term is +0): per row of the source its first and last active column (its span), and per
        # row of units the columns that the excitatory fields of the rows' spans can reach (~70 %
        # of the units are outside on the CPU preset); and inhibition is <= 0, so only a unit
        # that afferent and excitatory input lift above threshold needs its inhibitory sum (~15 %
        # of the units).  The sums that are computed run over the whole patch, vectorised
        # (reading only the active sources, or each field row clipped to its row's span, or
        # scattering from the active sources measured slower: docs/architecture.md).
        erows = disk_rows(geom.exc_field)
        Qe = erows.dy.size
        edy, ehw = _int_field(erows.dy), _int_field(erows.half_width)
        #: [buffer, row]: the first and last active column of a row of act_a (0) or act_b (1)
        spans = ti.field(ti.i32, shape=(2, NV, 2))
        self._keep += (edy, ehw, spans)

        @ti.func
        def set_span(buf, r, lo, hi):
            spans[buf, r, 0] = lo
            spans[buf, r, 1] = hi

        @ti.func
        def row_spans(src: T, buf, r):
            """spans[buf, r] = the first and last column of row r active in ``src`` (NV, -1: none)."""
            lo, hi = NV, -1
            row = (r + pad) * NP + pad
            for c in range(NV):
                if src[row + c] > 0.0:
                    lo = ti.min(lo, c)
                    hi = c
            set_span(buf, r, lo, hi)

        @ti.func
        def exc_reach(buf, r):
            """(lo, hi): the columns of row r whose excitatory fields can reach an active unit of
            the buffer's rows' spans (a superset: the hull over the field's rows); lo > hi if none."""
            lo, hi = NV, -1
            for q in range(Qe):
                rr = r + edy[q]
                if rr >= 0 and rr < NV:
                    if spans[buf, rr, 1] >= 0:
                        lo = ti.min(lo, spans[buf, rr, 0] - ehw[q])
                        hi = ti.max(hi, spans[buf, rr, 1] + ehw[q])
            return lo, hi

        @ti.func
        def settle_unit(j0, lo, hi, aff_in: T, w_exc: T, w_inh: T, src: T, dst: T, theta: T,
                        exc_strength: ti.f32, inh_strength: ti.f32):
            """One settling step of unit j, eq. 3, from ``src`` into ``dst`` (both padded); returns the
            new state.  The sparse step computes the excitatory sum only for columns lo .. hi of the
            unit's row (:func:`exc_reach` of ``src``'s spans)."""
            j = unit_index(j0)
            b = padded(j)
            e = 0.0
            if ti.static(sparse):
                if j % NV >= lo and j % NV <= hi:
                    e = field_dot(w_exc, j * Se, src, b - h_exc * NP - h_exc, NP, ep.rows, ep.width)
            else:
                e = field_dot(w_exc, j * Se, src, b - h_exc * NP - h_exc, NP, ep.rows, ep.width)
            x = aff_in[j] + exc_strength * e
            out = 0.0
            if ti.static(sparse):
                if x - theta[j] > 0.0:
                    inh = field_dot(w_inh, j * Si, src, b - h_inh * NP - h_inh, NP, ip.rows, ip.width)
                    out = ti.max(x + inh_strength * inh - theta[j], 0.0)
            else:
                inh = field_dot(w_inh, j * Si, src, b - h_inh * NP - h_inh, NP, ip.rows, ip.width)
                out = ti.max(x + inh_strength * inh - theta[j], 0.0)
            dst[b] = out
            return out

        alin, aslot = _int_field(geom.aff_field.dy * NL + geom.aff_field.dx), _int_field(ap.slot)
        ilin, islot = _int_field(geom.inh_field.dy * NP + geom.inh_field.dx), _int_field(ip.slot)
        self._keep += (alin, aslot, ilin, islot)

        @ti.func
        def learn_unit(j0, t0, on: T, off: T, act: T, w_aff: T, w_inh: T, theta: T, avg: T,
                       inh_rate: T, aff_rate: ti.f32, beta: ti.f32, lam: ti.f32, mu: ti.f32):
            """Unit j's homeostatic threshold (eq. 4) and normalised Hebbian learning (eq. 5) after
            image t; ``act`` padded.  Only the disk's slots of each patch are touched (the others
            stay 0); by the offsets' index, not the whole patch: these loops store, and do not
            vectorise either way (the patch's extra slots made learning slower, measured)."""
            j = unit_index(j0)
            b = padded(j)
            a = act[b]
            m = beta * avg[j] + (1.0 - beta) * a
            avg[j] = m
            theta[j] = theta[j] + lam * (m - mu)
            if a > 0.0:
                base = (t0 * NL + v2l[j // NV]) * NL + v2l[j % NV]
                total = 0.0
                w_on, w_off, w_i = 2 * j * Sa, (2 * j + 1) * Sa, j * Si
                for p in range(Pa):
                    k = aslot[p]
                    w0 = w_aff[w_on + k] + aff_rate * a * on[base + alin[p]]
                    w1 = w_aff[w_off + k] + aff_rate * a * off[base + alin[p]]
                    w_aff[w_on + k] = w0
                    w_aff[w_off + k] = w1
                    total += w0 + w1
                inv = 1.0 / total
                for p in range(Pa):
                    w_aff[w_on + aslot[p]] *= inv
                    w_aff[w_off + aslot[p]] *= inv
                rate = inh_rate[j] * a
                total = 0.0
                for p in range(Pi):
                    w = w_inh[w_i + islot[p]] + rate * act[b + ilin[p]]
                    w_inh[w_i + islot[p]] = w
                    total += w
                inv = 1.0 / total
                for p in range(Pi):
                    w_inh[w_i + islot[p]] *= inv

        @ti.kernel
        def afferent(t: ti.i32, on: nd1, off: nd1, w_aff: nd1, aff_in: nd1, act: nd1, theta: nd1,
                     aff_strength: ti.f32):
            for j in range(N):
                afferent_unit(j, t, on, off, w_aff, aff_in, act, theta, aff_strength)

        @ti.kernel
        def settle(aff_in: nd1, w_exc: nd1, w_inh: nd1, src: nd1, dst: nd1, theta: nd1,
                   exc_strength: ti.f32, inh_strength: ti.f32):
            if ti.static(sparse):
                for r in range(NV):
                    row_spans(src, 0, r)
            for j in range(N):
                lo, hi = 0, NV - 1
                if ti.static(sparse):
                    lo, hi = exc_reach(0, j // NV)
                settle_unit(j, lo, hi, aff_in, w_exc, w_inh, src, dst, theta, exc_strength, inh_strength)

        @ti.kernel
        def learn(t: ti.i32, on: nd1, off: nd1, act: nd1, w_aff: nd1, w_inh: nd1, theta: nd1, avg: nd1,
                  inh_rate: nd1, aff_rate: ti.f32, beta: ti.f32, lam: ti.f32, mu: ti.f32):
            for j in range(N):
                learn_unit(j, t, on, off, act, w_aff, w_inh, theta, avg, inh_rate, aff_rate, beta, lam, mu)

        self.lgn_block = lgn_block
        self.afferent_block = afferent_block
        self.unit = SimpleNamespace(afferent=afferent_unit, settle=settle_unit, learn=learn_unit, exc_reach=exc_reach,
                                    set_span=set_span, padded=padded)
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
        gb.dispatch(afferent, t, nd["on"], nd["off"], nd["w_aff"], nd["aff_in"],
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


#: The most images in one LGN block (``lgn_block``'s n; V1's t < MAX_IMAGES).
MAX_IMAGES = 256

#: The ndarray arguments of V1's iteration (name, dtype, ndim) and its float scalars.
ARRAY_ARGS = (("on", ti.f32, 1), ("off", ti.f32, 1),
              ("w_aff", ti.f32, 1), ("w_exc", ti.f32, 1), ("w_inh", ti.f32, 1), ("aff_in", ti.f32, 1),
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
