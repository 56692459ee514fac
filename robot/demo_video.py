"""Watch a controller reach: both cameras side by side, target and detected gripper marked.

``cortexsim robot demo --controller FILE|trn|kohonen|dls`` (:mod:`cortexsim.robot.cli`).  The
controller reaches seeded targets (:class:`cortexsim.robot.targets.TargetGenerator`) through
the same :class:`~cortexsim.robot.controllers.plant.ArmPlant` movement protocol as
``cortexsim robot evaluate``, so the errors shown are the evaluation's.  While the arm
settles after each command, frames are taken every ``1 / fps`` simulated seconds by
wrapping the arm's ``step`` for that movement only (:func:`frames_while_settling`):
rendering reads the simulation and never changes it, so the recorded reach is the
unrecorded one.  Each frame shows

* the target (yellow ring at its pixels ``u``) and the detected gripper (green cross at the
  vision's ``v``) in both cameras, and the gripper's trail since the target appeared;
* the target number, the movement number (0 = the coarse move, then eq. [3]'s
  corrections) and the errors: pixels, the mean over the two cameras of ``|v - u|``
  (:func:`~cortexsim.robot.controllers.plant.pixel_error`), and millimetres, the
  ground-truth distance of the marker centre from the target point.

Outputs by suffix (:data:`FORMATS`): ``.png`` an image strip, one row per movement (the
settled frame the controller saw); ``.gif`` an animation (Pillow, which matplotlib
requires); ``.mp4`` / ``.avi`` a video through OpenCV (``mp4v`` / ``MJPG``); the writers are
:mod:`cortexsim.viz.video`'s, shared with ``cortexsim animate``.  Every file is written atomically.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from cortexsim.errors import ConfigError, CortexsimError
from cortexsim.io import atomic_write_bytes
from cortexsim.viz.video import encode_gif, encode_png, write_via_temp_file, write_video_file

#: output suffix -> what is written
FORMATS = {".png": "image strip", ".gif": "animation", ".mp4": "video", ".avi": "video"}
BANNER_PX = 22                      # height of the text band above the two camera views
TARGET_RGB, GRIPPER_RGB, TRAIL_RGB = (255, 220, 0), (0, 255, 0), (255, 0, 255)
INSET_PX, ZOOM = 24, 4              # the zoomed inset: a 24 px square about the target, 4x


def output_format(path: str | Path) -> str:
    """What ``path``'s suffix asks for (:data:`FORMATS`), or a ConfigError naming the choices."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise ConfigError("--out", f"use .png (image strip), .gif (animation) or .mp4/.avi (video); "
                                   f"got {Path(path).name!r}")
    return FORMATS[suffix]


# ------------------------------------------------------------------------ drawing
def _point(u: float, v: float) -> tuple[int, int]:
    # Pixel-centre convention (cortexsim.robot.cameras): the centre of pixel j is j + 0.5.
    return int(round(u - 0.5)), int(round(v - 0.5))


def _draw_marks(out: np.ndarray, target_uv: np.ndarray | None, gripper_uv: np.ndarray, trail: np.ndarray,
                scale: float = 1.0, origin: tuple[float, float] = (0.0, 0.0)) -> None:
    """Trail, target ring and gripper cross drawn into ``out`` at ``scale`` about ``origin`` (pixels)."""
    o = np.asarray(origin, np.float64)

    def at(uv: np.ndarray) -> np.ndarray:
        return (np.asarray(uv, np.float64) - o) * scale

    seen = trail[np.all(np.isfinite(trail), axis=1)] if len(trail) else trail
    if len(seen) > 1:
        # Pixel-centre convention (cortexsim.robot.cameras): the centre of pixel j is j + 0.5.
        pts = np.round(at(seen) - 0.5).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(out, [pts], False, TRAIL_RGB, 1, cv2.LINE_AA)
    if target_uv is not None and np.all(np.isfinite(target_uv)):
        cv2.circle(out, _point(*at(target_uv)), int(round(6 * max(1.0, scale / 2))), TARGET_RGB, 1, cv2.LINE_AA)
    if np.all(np.isfinite(gripper_uv)):
        cv2.drawMarker(out, _point(*at(gripper_uv)), GRIPPER_RGB, cv2.MARKER_CROSS,
                       int(round(12 * max(1.0, scale / 2))), 1)


def mark_view(image: np.ndarray, target_uv: np.ndarray | None, gripper_uv: np.ndarray,
              trail: np.ndarray) -> np.ndarray:
    """One camera frame with the trail (polyline of past gripper pixels), target and gripper
    marked, and in its lower right corner a ZOOM x inset of the INSET_PX square about the
    target, where an error of a pixel is visible."""
    out = image.copy()
    _draw_marks(out, target_uv, gripper_uv, trail)
    if target_uv is None or not np.all(np.isfinite(target_uv)):
        return out
    h, w = image.shape[:2]
    half = INSET_PX // 2
    u0 = int(np.clip(round(target_uv[0]) - half, 0, w - INSET_PX))
    v0 = int(np.clip(round(target_uv[1]) - half, 0, h - INSET_PX))
    inset = cv2.resize(image[v0:v0 + INSET_PX, u0:u0 + INSET_PX], None, fx=ZOOM, fy=ZOOM,
                       interpolation=cv2.INTER_NEAREST)
    _draw_marks(inset, target_uv, gripper_uv, trail, ZOOM, (u0, v0))
    size = INSET_PX * ZOOM
    cv2.rectangle(inset, (0, 0), (size - 1, size - 1), (255, 255, 255), 1)
    out[h - size:, w - size:] = inset
    return out


def panel(images: list[np.ndarray], target_px: np.ndarray | None, gripper_px: np.ndarray,
          trail: np.ndarray, text: str) -> np.ndarray:
    """Both marked camera views side by side under a text banner (RGB uint8)."""
    trail = np.asarray(trail, np.float64).reshape(-1, 4)
    views = [mark_view(img, None if target_px is None else target_px[2 * i:2 * i + 2],
                       gripper_px[2 * i:2 * i + 2], trail[:, 2 * i:2 * i + 2]) for i, img in enumerate(images)]
    row = np.hstack(views)
    banner = np.full((BANNER_PX, row.shape[1], 3), 24, np.uint8)
    cv2.putText(banner, text, (6, BANNER_PX - 7), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (255, 255, 255), 1,
                cv2.LINE_AA)
    return np.vstack([banner, row])


# ---------------------------------------------------------------------- recording
@contextmanager
def frames_while_settling(arm, interval: float, capture: Callable[[], None]) -> Iterator[None]:
    """Call ``capture()`` every ``interval`` simulated seconds while ``arm`` steps.

    The arm's ``step`` is shadowed on the instance for the block's duration only; settling
    steps in 50 ms windows, so frames come at the first window end past each due time.
    """
    step, due = arm.step, [arm.time + interval]

    def stepping(duration: float | None = None) -> None:
        step(duration)
        if arm.time >= due[0] - 1e-9:
            due[0] = arm.time + interval
            capture()

    arm.step = stepping
    try:
        yield
    finally:
        del arm.step


@dataclass
class MoveRecord:
    """One movement: where it ended (pixels seen, errors) and the frames taken during it."""

    target: int
    move: int
    error_px: float
    error_mm: float
    frames: int


@dataclass
class ReachRecording:
    """Every frame of a demo (RGB panels), the settled frame of each movement, and the moves."""

    frames: list[np.ndarray] = field(default_factory=list)
    settled: list[np.ndarray] = field(default_factory=list)
    moves: list[MoveRecord] = field(default_factory=list)


class RecordingPlant:
    """An :class:`~cortexsim.robot.controllers.plant.ArmPlant` that films its movements.

    ``move`` is the plant's own (same clipping, settling and observation); frames are taken
    during the settling (every ``interval`` s, None: none) and at its end.  Everything else is
    the wrapped plant's, so a controller cannot tell the difference.
    """

    def __init__(self, plant, recording: ReachRecording, interval: float | None):
        self._plant, self._recording, self._interval = plant, recording, interval
        self._target_px: np.ndarray | None = None
        self._target_pos: np.ndarray | None = None
        self._label = ""
        self._trail: list[np.ndarray] = []
        self._index = self._move = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._plant, name)

    def aim(self, index: int, n_targets: int, target_px: np.ndarray, target_pos: np.ndarray) -> None:
        """The next movements go to target ``index`` (its pixels and ground-truth position)."""
        self._target_px, self._target_pos = np.asarray(target_px, np.float64), np.asarray(target_pos, np.float64)
        self._label, self._trail, self._index, self._move = f"target {index + 1}/{n_targets}", [], index, 0

    def _errors(self, px: np.ndarray) -> tuple[float, float]:
        from .controllers.plant import pixel_error
        err_px = pixel_error(px, self._target_px) if np.all(np.isfinite(px)) else float("nan")
        return err_px, float(np.linalg.norm(self._plant.true_position() - self._target_pos) * 1000.0)

    def _frame(self, images: list[np.ndarray], px: np.ndarray, state: str) -> np.ndarray:
        self._trail.append(np.asarray(px, np.float64))
        err_px, err_mm = self._errors(px)
        what = "coarse move" if self._move == 0 else f"correction {self._move}"
        px_text = "unseen" if not np.isfinite(err_px) else f"{err_px:.2f} px"
        text = f"{self._label}  move {self._move} ({what}, {state})  error {px_text}, {err_mm:.1f} mm"
        return panel(images, self._target_px, px, np.array(self._trail), text)

    def move(self, pressures: np.ndarray, mean: np.ndarray | None = None):
        arm, rec = self._plant.arm, self._recording
        n_before = len(rec.frames)

        def capture() -> None:
            obs = arm.observe()
            rec.frames.append(self._frame(obs["images"], obs["gripper_px"], "moving"))

        if self._interval is None:
            sent, obs = self._plant.move(pressures, mean)
        else:
            with frames_while_settling(arm, self._interval, capture):
                sent, obs = self._plant.move(pressures, mean)
        images = self._plant.last_images or arm.observe()["images"]
        settled = self._frame(images, obs.pixels, "settled")
        rec.frames.append(settled)
        rec.settled.append(settled)
        err_px, err_mm = self._errors(obs.pixels)
        rec.moves.append(MoveRecord(self._index, self._move, err_px, err_mm, len(rec.frames) - n_before))
        self._move += 1
        return sent, obs


def record_reaches(controller, plant, targets, fps: float | None) -> ReachRecording:
    """Reach every target in turn (as :func:`~cortexsim.robot.controllers.evaluation.evaluate_controller`
    does), filming at ``fps`` frames per simulated second (None: only the settled frames)."""
    recording = ReachRecording()
    filmed = RecordingPlant(plant, recording, None if fps is None else 1.0 / fps)
    for i, (px, pos) in enumerate(zip(targets.pixels, targets.positions)):
        filmed.aim(i, len(targets), px, pos)
        controller.reach(filmed, px, pos)
    return recording


# ------------------------------------------------------------------------ writing
def write_output(path: str | Path, frames: list[np.ndarray], rows: list[np.ndarray], fps: float) -> int:
    """Write ``frames`` (an animation or video) or ``rows`` (stacked into an image strip) by
    ``path``'s suffix, atomically; returns the number of frames (or rows) written."""
    path = Path(path)
    kind = output_format(path)
    if kind == "image strip":
        if not rows:
            raise CortexsimError("nothing to write: no movement was made")
        atomic_write_bytes(path, encode_png(np.vstack(rows)))
        return len(rows)
    if not frames:
        raise CortexsimError("nothing to write: no frame was recorded")
    if kind == "animation":
        atomic_write_bytes(path, encode_gif(frames, fps))
    else:
        write_via_temp_file(path, lambda tmp: write_video_file(tmp, frames, fps))
    return len(frames)


# --------------------------------------------------------------------------- demo
def reach_demo(spec: str, n_targets: int, seed: int, out: str | Path, fps: float) -> dict[str, Any]:
    """Film ``spec``'s controller reaching ``n_targets`` targets of ``seed`` into ``out``.

    Returns the record also written beside the output (``<out>.json``): the controller, the
    per-movement errors and the number of frames (or strip rows) written.
    """
    from .output import write_sidecar

    out = Path(out)
    kind = output_format(out)
    from .controllers.store import open_controller

    controller, settings, plant, generator, steps = open_controller(spec, seed)
    try:
        targets = generator.sample(n_targets, seed=seed)
        recording = record_reaches(controller, plant, targets, None if kind == "image strip" else fps)
    finally:
        plant.close()
        generator.close()
    n = write_output(out, recording.frames, recording.settled, fps)
    record = {"command": "robot demo", "controller": spec, "kind": controller.kind, "training_steps": steps,
              "seed": seed, "targets": n_targets, "format": kind, "fps": fps if kind != "image strip" else None,
              "frames": n, "moves": [vars(m) for m in recording.moves],
              "final_error_px": [m.error_px for m in _last_moves(recording.moves)],
              "final_error_mm": [m.error_mm for m in _last_moves(recording.moves)]}
    write_sidecar(out, record)
    return record


def _last_moves(moves: list[MoveRecord]) -> list[MoveRecord]:
    """The last movement of each target (where its reach ended)."""
    last: dict[int, MoveRecord] = {}
    for m in moves:
        last[m.target] = m
    return [last[k] for k in sorted(last)]
