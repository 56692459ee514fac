"""``cortexsim animate RUN_DIR``: films of a map forming (cortexsim.formation, cortexsim.viz.video)."""

from __future__ import annotations

import json
import math

import numpy as np

from cortexsim.analysis.gratings import stability_index
from cortexsim.formation import formation_frames, main, render_frames
from run_folders import write_gcal_folder, write_som_folder


def gif_frames(path) -> list[np.ndarray]:
    from PIL import Image

    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append(np.asarray(im.convert("RGB")))
    return out


def test_animate_is_a_cortexsim_command():
    import importlib

    from cortexsim.cli import EXTENSIONS

    mod, fn = EXTENSIONS["animate"].split(":")  # what build_parser registers (without importing ray here)
    assert getattr(importlib.import_module(mod), fn) is importlib.import_module("cortexsim.formation").register


def test_gcal_film_has_a_frame_per_snapshot_and_the_final_map(tmp_path, capsys):
    run = tmp_path / "gcal"
    pref, _ = write_gcal_folder(run, {10: 1.0, 20: 0.3})
    out = tmp_path / "films" / "gcal.gif"
    assert main(["animate", str(run), "--out", str(out), "--fps", "2", "--quiet"]) == 0
    assert "3 frames" in capsys.readouterr().out
    side = json.loads((tmp_path / "films" / "gcal.gif.json").read_text())
    assert side["steps"] == [10, 20, 40] and side["frames"] == 3 == len(gif_frames(out))
    expected = [stability_index((pref + d) % np.pi, pref) for d in (1.0, 0.3)] + [1.0]
    assert side["captions"] == [[f"SI vs final = {si:.2f}"] for si in expected]
    assert side["model"] == "gcal" and side["backend"] == "cpu" and side["seed"] == side["config"]["experiment"]["seed"]
    assert side["fps"] == 2.0 and {"cortexsim", "opencv", "pillow"} <= set(side["versions"])


def test_som_and_elastic_net_captions_are_their_schedules(tmp_path):
    cfg = write_som_folder(tmp_path / "som", [100, 200])
    _, _, frames = formation_frames(tmp_path / "som")
    assert [f.step for f in frames] == [100, 200, 300]  # snapshots, then weights.npz
    (s0, s1), (e0, e1) = cfg["train"]["sigma"], cfg["train"]["epsilon"]
    for f in frames:  # eqs. [10] and [8]: exponential from the initial to the final value
        frac = f.step / cfg["train"]["n_steps"]
        assert f.values == (f"\u03c3 = {s0 * (s1 / s0) ** frac:.3g}", f"\u03b5 = {e0 * (e1 / e0) ** frac:.3g}")
    cfg = write_som_folder(tmp_path / "en", [150], model="elastic_net", final=False)
    _, _, frames = formation_frames(tmp_path / "en")
    (k0, k1), (a0, a1) = cfg["elastic_net"]["k_width"], cfg["elastic_net"]["alpha"]
    assert [f.step for f in frames] == [150]
    assert frames[0].values == (f"K = {k0 * (k1 / k0) ** 0.5:.3g}", f"\u03b1 = {a0 * (a1 / a0) ** 0.5:.3g}")


def test_od_contours_are_drawn_only_where_the_model_has_ocular_dominance(tmp_path):
    write_som_folder(tmp_path / "od", [100], final=False)
    write_som_folder(tmp_path / "flat", [100], with_od=False, final=False)
    images = {}
    for name in ("od", "flat"):
        cfg, info, frames = formation_frames(tmp_path / name)
        assert (frames[0].od is None) == (name == "flat")
        images[name] = render_frames(frames, cfg, info)[0]
    # Inside the map (the same colours in both films) black pixels are OD borders only.
    rows, cols = slice(150, 450), slice(110, 410)
    dark = {k: int((im[rows, cols].max(axis=2) < 40).sum()) for k, im in images.items()}
    bright = np.abs(images["od"].astype(int) - images["flat"].astype(int))[rows, cols].max(axis=2) > 60
    assert dark["od"] > dark["flat"] + 100 and bright.sum() > 100


def test_bad_out_missing_snapshots_and_missing_codec_are_one_line(tmp_path, capsys, monkeypatch):
    run = tmp_path / "som"
    write_som_folder(run, [100])
    assert main(["animate", str(run), "--out", str(tmp_path / "film.webm")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out" in err and ".gif" in err and ".mp4" in err
    assert main(["animate", str(run), "--fps", "0", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--fps" in err
    empty = tmp_path / "empty"
    write_som_folder(empty, [], final=True)
    assert main(["animate", str(empty), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no snapshots" in err

    import cv2

    class NoCodec:
        def __init__(self, *args):
            pass

        def isOpened(self) -> bool:
            return False

    import cortexsim.formation

    def no_drawing(*args, **kwargs):
        raise AssertionError("frames drawn before the codec was checked")

    monkeypatch.setattr(cv2, "VideoWriter", NoCodec)
    monkeypatch.setattr(cortexsim.formation, "render_frames", no_drawing)
    video = tmp_path / "film.mp4"
    assert main(["animate", str(run), "--out", str(video), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "codec missing" in err and ".gif" in err
    assert not video.exists() and not (tmp_path / "film.mp4.json").exists()


def test_mp4_holds_every_frame(tmp_path):
    import cv2

    run = tmp_path / "som"
    write_som_folder(run, [100, 200])
    video = tmp_path / "film.mp4"
    rc = main(["animate", str(run), "--out", str(video), "--quiet"])
    if rc == 2:  # this OpenCV has no mp4 encoder: the clear message, nothing written
        assert not video.exists()
        return
    cap = cv2.VideoCapture(str(video))
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    assert n == 3 == json.loads((tmp_path / "film.mp4.json").read_text())["frames"]
    assert math.isclose(json.loads((tmp_path / "film.mp4.json").read_text())["fps"], 4.0)
