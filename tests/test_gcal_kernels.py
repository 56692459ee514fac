"""GCAL kernels (Stevens, Law, Antolík & Bednar 2013): known answers and a numpy reference."""

from __future__ import annotations

import numpy as np
import pytest

from cortexsim.features.gcal_stimuli import ElongatedGaussians
from cortexsim.kernels.gcal_geometry import (PATCH_LANES, disk_offsets, gaussian_on, lateral_inside, make_geometry,
                                             patch_layout)
from cortexsim.models.gcal_network import GCALNetwork, GCALParams, lgn_kernels
from gcal_reference import iteration_reference, lgn_reference
from thread_paths import thread_paths

# small sheets: V1 10 x 10, LGN and retina at density 12 (the fields still span several units)
TINY = dict(v1_density=10.0, lgn_density=12.0, retina_density=12.0)


def _images(geom, n, seed, contrast=1.0):
    src = ElongatedGaussians(contrast=contrast)
    return src.render(src.sample(n, np.random.default_rng(seed)), geom.retina_centres)


def test_disk_offsets_are_the_lattice_points_inside_the_radius():
    d = disk_offsets(0.25, 8.0)  # radius 2 units: the 13 lattice points with dy^2 + dx^2 <= 4
    assert d.size == 13
    assert set(zip(d.dy.tolist(), d.dx.tolist())) == {(y, x) for y in range(-2, 3) for x in range(-2, 3)
                                                      if y * y + x * x <= 4}


def test_lgn_fields_sum_as_designed():
    geom = make_geometry(**TINY)
    dog, gcw = lgn_kernels(geom, GCALParams())
    assert abs(float(dog.sum())) < 1e-6          # centre minus surround, both L1-normalised
    assert dog[(geom.lgn_field.dy == 0) & (geom.lgn_field.dx == 0)][0] > 0  # ON centre
    assert float(gcw.sum()) == pytest.approx(1.0, abs=1e-6)
    assert float(gaussian_on(geom.aff_field, 12.0, 0.1).sum()) == pytest.approx(1.0)


@pytest.mark.parametrize("gain_control", [True, pytest.param(False, marks=pytest.mark.slow)])
def test_uniform_retina_gives_no_lgn_response(cpu, gain_control):
    geom = make_geometry(**TINY)
    net = GCALNetwork(geom, GCALParams(gain_control=gain_control))
    on, off = net.lgn_activity(np.full((geom.n_retina, geom.n_retina), 0.8, np.float32))
    assert np.abs(on).max() < 1e-4 and np.abs(off).max() < 1e-4
    # and an oriented pattern does drive both sheets
    on, off = net.lgn_activity(_images(geom, 1, 0)[0])
    assert on.max() > 0.05 and off.max() > 0.05


@pytest.mark.parametrize("gain_control", [True, pytest.param(False, marks=pytest.mark.slow)])
def test_one_iteration_matches_numpy_reference(arch, gain_control):
    geom = make_geometry(**TINY)
    p = GCALParams(gain_control=gain_control)  # the paper's strengths, the L model's too
    net = GCALNetwork(geom, p)
    net.initialize(np.random.default_rng(5))
    before = net.get_arrays()
    img = _images(geom, 1, 7)[0]
    dog, gcw = lgn_kernels(geom, p)
    on_ref, off_ref = lgn_reference(geom, p, img, dog, gcw)
    on, off = net.lgn_activity(img)
    np.testing.assert_allclose(on, on_ref, rtol=2e-4, atol=1e-5)
    np.testing.assert_allclose(off, off_ref, rtol=2e-4, atol=1e-5)
    act_ref, after_ref = iteration_reference(geom, p, img, dog, gcw, before)
    assert act_ref.max() > 0  # the reference is not trivially zero
    np.testing.assert_allclose(net.respond(img[None])[0], act_ref, rtol=1e-3, atol=1e-4)
    net.train(img[None])
    after = net.get_arrays()
    for name in after:
        np.testing.assert_allclose(after[name], after_ref[name], rtol=1e-3, atol=1e-6, err_msg=name)
    assert not np.allclose(after["w_aff"], before["w_aff"])  # learning happened


@pytest.mark.parametrize("radius", [0.0, 0.1, 0.23, 0.375])
def test_patch_layout_puts_each_offset_in_its_square_cell(radius):
    disk = disk_offsets(radius, 24.0)
    lay = patch_layout(disk)
    h = int(np.abs(disk.dy).max())
    assert lay.rows == 2 * h + 1 and lay.width % PATCH_LANES == 0 and 0 <= lay.overhang < PATCH_LANES
    row, col = np.divmod(lay.slot, lay.width)
    np.testing.assert_array_equal(row, disk.dy + h)
    np.testing.assert_array_equal(col, disk.dx + h)
    w = np.random.default_rng(0).random((3, disk.size)).astype(np.float32)
    patch = lay.scatter(w)
    assert patch.shape == (3, lay.size) and np.count_nonzero(patch) == w.size  # 0 off the disk
    np.testing.assert_array_equal(lay.gather(patch), w)


def test_patch_slots_off_the_disk_stay_zero_through_learning(cpu):
    # the kernels sum whole patches: a weight grown off the disk would be a connection GCAL has not
    geom = make_geometry(**TINY)
    net = GCALNetwork(geom, GCALParams(aff_lr=5.0, inh_lr=5.0))
    net.initialize(np.random.default_rng(1))
    net.train(_images(geom, 20, 2))
    N = geom.n_v1 ** 2
    for name, field, shape in (("w_aff", "aff", (N, 2, -1)), ("w_inh", "inh", (N, -1)), ("w_exc", "exc", (N, -1))):
        lay = net.patches[field]
        raw = getattr(net, name).to_numpy().reshape(shape)
        off = np.ones(lay.size, bool)
        off[lay.slot] = False
        assert off.any() and np.all(raw[..., off] == 0), name
        assert np.abs(raw[..., lay.slot]).max() > 0


def test_normalisation_keeps_each_field_sum(cpu):
    geom = make_geometry(**TINY)
    net = GCALNetwork(geom, GCALParams(aff_lr=5.0, inh_lr=5.0))  # large rates: large changes to renormalise
    net.initialize(np.random.default_rng(1))
    before = net.get_arrays()
    net.train(_images(geom, 20, 2))
    w = net.get_arrays()
    np.testing.assert_allclose(w["w_aff"].sum(axis=(1, 2)), 1.0, atol=1e-5)   # ON and OFF jointly
    np.testing.assert_allclose(w["w_inh"].sum(axis=1), 1.0, atol=1e-5)
    np.testing.assert_array_equal(w["w_exc"], before["w_exc"])                  # not learned
    outside = ~lateral_inside(geom.n_v1, geom.inh_field)
    assert np.all(w["w_inh"][outside] == 0)  # no weight grows on a connection that does not exist
    assert np.abs(w["w_aff"] - before["w_aff"]).max() > 1e-3


def test_settling_without_lateral_connections_is_the_afferent_response(cpu):
    geom = make_geometry(**TINY)
    p = GCALParams(exc_strength=0.0, inh_strength=0.0)
    net = GCALNetwork(geom, p)
    net.initialize(np.random.default_rng(3))
    img = _images(geom, 1, 4)[0]
    on, off = net.lgn_activity(img)
    st = net.get_arrays()
    rows = geom.v1_to_lgn
    a = geom.aff_field
    pre = np.stack([np.stack([src[np.ix_(rows + a.dy[q], rows + a.dx[q])] for q in range(a.size)], -1)
                    for src in (on, off)], axis=2).reshape(-1, 2, a.size)
    expected = np.maximum(p.aff_strength * (st["w_aff"] * pre).sum(axis=(1, 2)) - st["theta"], 0)
    got = net.respond(img[None])[0].ravel()
    assert expected.max() > 0
    np.testing.assert_allclose(got, expected, rtol=1e-4, atol=1e-6)


def test_afferent_response_is_the_linear_afferent_sum(arch):
    # Stevens et al.'s map measurement: gamma_A sum w eta_LGN for every image of a block, with the
    # lateral connections and the threshold present but not applied
    geom = make_geometry(**TINY)
    p = GCALParams(theta_init=0.3)
    net = GCALNetwork(geom, p)
    net.initialize(np.random.default_rng(3))
    imgs = _images(geom, 3, 9)
    st = net.get_arrays()
    rows, a = geom.v1_to_lgn, geom.aff_field
    got = net.afferent_response(imgs)
    for t, img in enumerate(imgs):
        on, off = net.lgn_activity(img)
        pre = np.stack([np.stack([src[np.ix_(rows + a.dy[q], rows + a.dx[q])] for q in range(a.size)], -1)
                        for src in (on, off)], axis=2).reshape(-1, 2, a.size)
        expected = p.aff_strength * (st["w_aff"] * pre).sum(axis=(1, 2))
        assert (expected < 0.3).any() and expected.max() > 0   # some units below the threshold
        np.testing.assert_allclose(got[t].ravel(), expected, rtol=1e-4, atol=1e-6)
    assert not np.allclose(got[0], got[1])


def test_homeostatic_threshold_moves_toward_target(cpu):
    geom = make_geometry(**TINY)
    mu = 0.024
    net = GCALNetwork(geom, GCALParams(mu=mu))
    net.initialize(np.random.default_rng(0))
    theta0 = net.theta.to_numpy().copy()
    net.train(_images(geom, 30, 1))            # strong input: activity far above mu
    a1, th1 = net.avg.to_numpy(), net.theta.to_numpy()
    assert a1.mean() > mu and th1.mean() > theta0.mean()
    blank = np.zeros((30, geom.n_retina, geom.n_retina), np.float32)
    net.train(blank)                            # no input: no activity, the average decays
    a2, th2 = net.avg.to_numpy(), net.theta.to_numpy()
    assert np.all(a2 < a1 + 1e-7)
    # once the smoothed activity is below mu the threshold falls
    below = a2 < mu
    net.train(blank[:5])
    assert below.any() and np.all(net.theta.to_numpy()[below] < th2[below])


def test_fixed_threshold_without_homeostasis(cpu):
    geom = make_geometry(**TINY)
    net = GCALNetwork(geom, GCALParams(homeostasis=False, gain_control=False, lgn_strength=2.33,
                                       aff_strength=1.0))
    net.initialize(np.random.default_rng(0))
    net.train(_images(geom, 10, 1))
    np.testing.assert_array_equal(net.theta.to_numpy(), np.float32(net.params.theta_init))



def test_sparse_settling_over_iterations_matches_numpy(arch):
    # The default kernels read only active V1 (and LGN ON) units and skip sums that cannot lift a
    # unit above threshold: four iterations against the float64 numpy transcription.
    geom = make_geometry(**TINY)
    p = GCALParams()
    net = GCALNetwork(geom, p)
    net.initialize(np.random.default_rng(8))
    state = {k: v.astype(np.float64) for k, v in net.get_arrays().items()}
    dog, gcw = lgn_kernels(geom, p)
    for img in _images(geom, 4, 9):
        act_ref, state = iteration_reference(geom, p, img, dog, gcw, state)
        net.train(img[None])
    final = net.v1_activity()
    assert 0 < np.mean(final > 0) < 0.9  # sparse: some units active, many exactly 0
    np.testing.assert_allclose(final, act_ref, rtol=1e-3, atol=1e-4)
    got = net.get_arrays()
    for name in got:
        np.testing.assert_allclose(got[name], state[name], rtol=1e-3, atol=1e-6, err_msg=name)
    from cortexsim.errors import ConfigError

    got["w_inh"][0, 0] = -0.1  # the skipped inhibitory sums rely on w_inh >= 0
    with pytest.raises(ConfigError, match="w_inh"):
        net.set_arrays(got)


@pytest.mark.slow
def test_sparse_and_dense_settling_agree_over_iterations(cpu):
    geom = make_geometry(**TINY)
    nets = [GCALNetwork(geom, GCALParams(), sparse=s) for s in (True, False)]
    imgs = _images(geom, 10, 3)
    for net in nets:
        net.initialize(np.random.default_rng(2))
        net.train(imgs)
    a, b = (net.get_arrays() for net in nets)
    for name in a:
        np.testing.assert_allclose(a[name], b[name], rtol=1e-3, atol=1e-6, err_msg=name)
    np.testing.assert_allclose(nets[0].respond(imgs[:3]), nets[1].respond(imgs[:3]), rtol=1e-3, atol=1e-4)


def test_two_thread_block_is_bit_for_bit_the_same_however_the_threads_ran(cpu):
    # kernels.gcal_two_core runs a block of V1 iterations in one launch, rows split between two
    # threads.  Whether the threads met, one ran alone, or one handed its rows over mid-block,
    # every array must be identical (a load-dependent result would break reproducibility), and
    # equal the graph path's, which runs the same per-unit functions compiled in other kernels
    # (the same up to float rounding).
    geom = make_geometry(**TINY)
    imgs = _images(geom, 12, 6)
    graph = GCALNetwork(geom, GCALParams())
    graph.initialize(np.random.default_rng(4))
    start = graph.get_arrays()
    graph.train(imgs, two_core=False)
    expected = {**graph.get_arrays(), "act": graph.v1_activity()}
    expected_resp = graph.respond(imgs[:3], two_core=False)
    assert np.abs(expected["w_aff"] - start["w_aff"]).max() > 1e-4  # it learned
    net = GCALNetwork(geom, GCALParams())
    two = net.kernel.two_core()
    first = None
    for name in thread_paths(two):
        net.set_arrays(start)
        net.train(imgs[:5], two_core=True)  # two launches: blocks need not be whole
        net.train(imgs[5:], two_core=True)
        got = {**net.get_arrays(), "act": net.v1_activity()}
        first = got if first is None else first
        for key in got:
            np.testing.assert_array_equal(got[key], first[key], err_msg=f"{name}: {key}")
            np.testing.assert_allclose(got[key], expected[key], rtol=1e-5, atol=1e-7, err_msg=f"{name}: {key}")
        resp = net.respond(imgs[:3], two_core=True)  # learning and homeostasis off: the state is unchanged
        for key, value in net.get_arrays().items():
            np.testing.assert_array_equal(value, got[key], err_msg=f"{name}: respond changed {key}")
        first_resp = resp if name == "both" else first_resp
        np.testing.assert_array_equal(resp, first_resp, err_msg=name)
        np.testing.assert_allclose(resp, expected_resp, rtol=1e-5, atol=1e-7)
        report = two.last_launch()
        if name == "alone":
            assert report["alone_from"] == 0
        if name == "hand-over":  # a wait of one spin is slow: one thread finished alone
            assert report["alone_from"] is not None


def test_lgn_block_equals_one_image_at_a_time(cpu):
    # a block of images' LGN activity in one launch: each image as if alone
    geom = make_geometry(**TINY)
    net = GCALNetwork(geom, GCALParams())
    imgs = _images(geom, 3, 11)
    singles = [net.lgn_activity(img) for img in imgs]
    lg = net.run_lgn(imgs, full=True)
    n = geom.n_lgn
    on, off = (lg[k].to_numpy()[:3 * n * n].reshape(3, n, n) for k in ("on", "off"))
    for t, (on1, off1) in enumerate(singles):
        np.testing.assert_array_equal(on[t], on1)
        np.testing.assert_array_equal(off[t], off1)
    assert not np.array_equal(singles[0][0], singles[1][0])  # different images, different activity
