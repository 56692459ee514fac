"""Drawing: colour coding, map.png, Fig. 4 and statistics panels, and the figure script."""

import importlib.util
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from cortexsim.analysis import analyse_map, find_pinwheels, map_overlays  # noqa: E402
from pictures import assert_is_picture  # noqa: E402
from cortexsim.analysis.synthetic import bandpass_field, bandpass_od  # noqa: E402
from cortexsim.viz import orientation_rgb, plot_fig4, plot_orientation_ocularity, plot_statistics  # noqa: E402


def test_orientation_rgb_colour_circle():
    phi = np.array([[0.0, np.pi / 3, 2 * np.pi / 3, np.pi - 1e-12]])
    rgb = orientation_rgb(phi)
    assert rgb.shape == (1, 4, 3)
    # 180 deg go once around the hue circle: 0 red, 60 deg green, 120 deg blue, 180 = 0 again
    np.testing.assert_allclose(rgb[0, 0], [1, 0, 0], atol=1e-9)
    np.testing.assert_allclose(rgb[0, 1], [0, 1, 0], atol=1e-9)
    np.testing.assert_allclose(rgb[0, 2], [0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(rgb[0, 3], [1, 0, 0], atol=1e-6)
    q = np.array([[0.0, 0.5, 1.0, 1.0]])
    dim = orientation_rgb(phi, q)
    np.testing.assert_allclose(dim[0, 0], 0.0)  # q = 0: black
    np.testing.assert_allclose(dim[0, 1].max(), 0.5, atol=1e-9)


def test_plot_orientation_ocularity_marks_pinwheels(tmp_path):
    f, od = bandpass_field((64, 64), 16.0, seed=31), bandpass_od((64, 64), 19.0, seed=32)
    phi, q = np.mod(np.angle(f) / 2, np.pi), np.abs(f)
    pw = find_pinwheels(f)
    ax = plot_orientation_ocularity(phi, q, od, pinwheels=pw, title="t")
    marked = sum(len(c.get_offsets()) for c in ax.collections if hasattr(c, "get_offsets")
                 and c.get_label() in ("+1/2", "\N{MINUS SIGN}1/2"))
    assert marked == len(pw) > 0
    ax.figure.savefig(tmp_path / "map.png")
    assert_is_picture(tmp_path / "map.png")


def test_fig4_and_statistics_png(tmp_path):
    f, od = bandpass_field((64, 64), 16.0, seed=33), bandpass_od((64, 64), 19.0, seed=34)
    overlays = map_overlays(f)
    fig = plot_fig4(f, overlays, od=od)
    left, right = fig.axes[:2]
    # the right panel draws every measured iso-orientation line and no other; the left none
    assert len(right.get_lines()) == sum(len(lines) for _, lines in overlays.iso_lines) > 0
    assert len(left.get_lines()) == 0
    fig.savefig(tmp_path / "fig4.png")
    plot_statistics(analyse_map(f, od)).savefig(tmp_path / "stats.png")
    plot_statistics(analyse_map(f)).savefig(tmp_path / "stats_no_od.png")  # undefined panels say why
    for name in ("fig4.png", "stats.png", "stats_no_od.png"):
        assert_is_picture(tmp_path / name)


def test_figure_script_on_run_folder(tmp_path, monkeypatch):
    script = Path(__file__).resolve().parents[1] / "figures" / "fig4_orientation_map.py"
    spec = importlib.util.spec_from_file_location("fig4_script", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    f, od = bandpass_field((48, 48), 12.0, seed=35), bandpass_od((48, 48), 14.0, seed=36)
    w = np.zeros((48, 48, 5))
    w[..., 2], w[..., 3], w[..., 4] = f.real, f.imag, od
    run = tmp_path / "run1"
    run.mkdir()
    np.savez(run / "weights.npz", weights=w)
    assert mod.main([str(run), "--out", str(tmp_path / "out")]) == 0
    for name in ("fig4_orientation_map_run1", "fig4_orientation_map_run1_stats"):
        assert (tmp_path / "out" / f"{name}.png").exists() and (tmp_path / "out" / f"{name}.json").exists()
    with pytest.raises(SystemExit):
        mod.main(["--out", str(tmp_path / "out")])
