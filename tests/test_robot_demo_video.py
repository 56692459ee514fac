"""``cortexsim robot demo --controller``: films of a controller reaching (cortexsim.robot.demo_video)."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

import cortexsim.robot  # noqa: F401  (chooses MUJOCO_GL before mujoco renders)
from cortexsim.errors import ConfigError
from cortexsim.robot import gl
from cortexsim.robot.cli import main
from cortexsim.robot.demo_video import BANNER_PX, output_format
from robot_tiny import write_tiny_preset

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('robot_demo_video')

GL_OK, GL_REASON = gl.available()
needs_gl = pytest.mark.skipif(not GL_OK, reason=f"rendering tests skipped: {GL_REASON}")
VIEW_H, VIEW_W = 240, 320      # the 3-DoF preset's cameras


@pytest.fixture(scope="module")
def preset(tmp_path_factory):
    """A tiny untrained TRN saved once as a controller file (so the demos skip sizing its map)."""
    folder = tmp_path_factory.mktemp("demo")
    toml = write_tiny_preset(folder / "tiny.toml", n_units=6, n_steps=4, settle_time=0.6)
    assert main(["train", str(toml), "--steps", "0", "--out", str(folder / "run")]) == 0
    return folder / "run" / "controller.npz"


def test_bad_output_extension_is_one_clear_message(capsys):
    with pytest.raises(ConfigError, match=r"--out.*\.png.*\.gif.*\.mp4"):
        output_format("reach.webm")
    assert main(["demo", "--controller", "trn", "--out", "reach.txt"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out" in err and ".gif" in err and "reach.txt" in err
    assert main(["demo", "--controller", "trn", "--targets", "0", "--out", "reach.png"]) == 2
    assert "--targets" in capsys.readouterr().err


@needs_gl
def test_png_strip_has_one_row_per_move_and_the_evaluation_errors(preset, tmp_path, capsys):
    out = tmp_path / "reach.png"
    assert main(["demo", "--controller", str(preset), "--targets", "2", "--seed", "4", "--out", str(out)]) == 0
    side = json.loads((tmp_path / "reach.png.json").read_text())
    img = cv2.imread(str(out))
    assert img.shape == (len(side["moves"]) * (BANNER_PX + VIEW_H), 2 * VIEW_W, 3)
    assert side["frames"] == len(side["moves"]) and side["kind"] == "trn"
    assert [m["target"] for m in side["moves"]][0] == 0 and side["moves"][-1]["target"] == 1
    # Filming does not change the reach: the errors are those of `robot evaluate` (same seeds).
    capsys.readouterr()
    assert main(["evaluate", str(preset), "--targets", "2", "--seed", "4", "--json"]) == 0
    evaluated = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert np.allclose(side["final_error_px"], evaluated["errors_px"])
    assert np.allclose(side["final_error_mm"], evaluated["errors_mm"])


@needs_gl
def test_gif_and_video_frame_counts_match_the_record(preset, tmp_path):
    from PIL import Image

    gif = tmp_path / "reach.gif"
    assert main(["demo", "--controller", str(preset), "--targets", "1", "--seed", "2", "--fps", "5",
                 "--out", str(gif)]) == 0
    side = json.loads((tmp_path / "reach.gif.json").read_text())
    with Image.open(gif) as im:
        assert im.n_frames == side["frames"] == sum(m["frames"] for m in side["moves"])
        assert im.size == (2 * VIEW_W, BANNER_PX + VIEW_H)
    # Frames during the settling as well as the settled one of each move.
    assert side["frames"] > len(side["moves"])
    video = tmp_path / "reach.mp4"
    rc = main(["demo", "--controller", str(preset), "--targets", "1", "--seed", "2", "--fps", "5",
               "--out", str(video)])
    if rc == 2:        # OpenCV built without an mp4 encoder: the clear message, and nothing written
        assert not video.exists()
        return
    assert rc == 0
    cap = cv2.VideoCapture(str(video))
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    assert n == json.loads((tmp_path / "reach.mp4.json").read_text())["frames"] == side["frames"]
