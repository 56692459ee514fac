"""``cortexsim animate RUN_DIR``: a film of a run's map forming, from its snapshots.

    cortexsim animate RUN_DIR [--out formation.gif|.mp4|.avi] [--fps F] [--quiet]

Each frame is one snapshot of the run folder (``snapshots/weights_<step>.npz``), then the
final map: orientation preference as hue and selectivity as brightness (the colour circle
of ``map.png``, brightness scaled by the largest selectivity of the whole film so the
map is seen to sharpen), and

* SOM and elastic net (``cortexsim.runner``): the preference phi = arg(w_3 + i w_4) / 2 and
  selectivity q = |w_3 + i w_4| of the prototypes (Obermayer, Blasdel & Schulten 1992), the
  ocular-dominance borders (zero contour of w_5 - <w_5>) in black, the step with the
  schedules' values at that step: sigma(t) and epsilon(t) of Schulten & Zeller eqs. [10]
  and [8] (SOM), the width K(t) and rate alpha(t) (elastic net, Durbin & Mitchison 1990);
* GCAL (:mod:`cortexsim.gcal_run`): the map measured with sine gratings, the iteration and
  the stability index of Stevens et al. (2013) against the final map; GCAL has no ocular
  dominance, so no OD contours.

The file is written atomically (:mod:`cortexsim.viz.video`), and ``<out>.json`` beside it
records the run, its config, seed and backend, the steps shown and the versions.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .errors import ConfigError

#: frames per second of the film unless --fps says otherwise
DEFAULT_FPS = 4.0
#: the film's frame size in pixels (even sides: some video codecs need them)
FRAME_W, FRAME_H = 520, 600


@dataclass(frozen=True)
class MapFrame:
    """One frame's map: ``preference`` in [0, pi), ``selectivity`` >= 0, optional ``od``, its
    ``step`` and the caption's values after it (e.g. ``"sigma = 3.2"``)."""

    step: int
    preference: np.ndarray
    selectivity: np.ndarray
    od: np.ndarray | None
    values: tuple[str, ...]


def _snapshot_files(run_dir: Path) -> list[Path]:
    files = sorted((run_dir / "snapshots").glob("weights_*.npz"))
    if not files:
        raise ConfigError(str(run_dir), "has no snapshots (snapshots/weights_<step>.npz) to animate; "
                                        "run with output.snapshot_every below train.n_steps")
    return files


def _schedule_values(cfg: dict[str, Any], step: int) -> tuple[str, ...]:
    """The caption's learning parameters at ``step``: the model's own schedules (eqs. [8], [10])."""
    from .validation import check_schedule

    n = int(cfg["train"]["n_steps"])
    if cfg["experiment"]["model"] == "elastic_net":
        en = cfg["elastic_net"]
        k, a = check_schedule(en["k_width"], "k_width", n), check_schedule(en["alpha"], "alpha", n)
        return f"K = {k(step):.3g}", f"\u03b1 = {a(step):.3g}"
    sig, eps = check_schedule(cfg["train"]["sigma"], "sigma", n), check_schedule(cfg["train"]["epsilon"], "epsilon", n)
    return f"\u03c3 = {sig(step):.3g}", f"\u03b5 = {eps(step):.3g}"


def _weights_frame(path: Path, cfg: dict[str, Any]) -> MapFrame:
    from .io import load_npz

    try:
        arrays, meta = load_npz(path)
    except (OSError, ValueError, KeyError) as exc:
        raise ConfigError(str(path), f"cannot be read ({exc})") from None
    w = arrays.get("weights")
    if w is None or w.ndim != 3 or w.shape[2] != 5 or not np.isfinite(w).all():
        raise ConfigError(str(path), "needs finite 'weights' of a cortical map (H, W, 5), got "
                                     f"{None if w is None else w.shape}")
    field = w[..., 2].astype(np.float64) + 1j * w[..., 3]
    od = w[..., 4].astype(np.float64)
    has_od = np.ptp(od) > 1e-6 * (1 + np.abs(od).max())  # as map.png: a constant z has no borders
    step = int(meta.get("step", 0))
    return MapFrame(step, (np.angle(field) % (2 * np.pi)) / 2, np.abs(field), od if has_od else None,
                    _schedule_values(cfg, step))


def formation_frames(run_dir: str | Path) -> tuple[dict[str, Any], dict[str, Any], list[MapFrame]]:
    """(config, run.json, frames by step) of a run folder: its snapshots, then its final map if it has one."""
    import json

    from .analysis.gcal_analysis import load_gcal_maps, run_config
    from .analysis.gratings import stability_index

    path = Path(run_dir)
    if not (path / "run.json").is_file():
        raise ConfigError(str(path), "is not a cortexsim run folder (no run.json); make one with: cortexsim run PRESET")
    cfg = run_config(path)
    model = cfg.get("experiment", {}).get("model")
    if model not in ("som", "elastic_net", "gcal"):
        raise ConfigError(str(path / "config.toml"), f"experiment.model must be som, elastic_net or gcal, got {model!r}")
    files = _snapshot_files(path)
    try:
        info = json.loads((path / "run.json").read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(str(path / "run.json"), f"is not valid JSON ({exc})") from None
    if model == "gcal":
        if not (path / "orientation_map.npz").is_file():
            raise ConfigError(str(path), "GCAL run is unfinished (no orientation_map.npz, the final map its "
                                         f"stability index needs); finish it with: cortexsim resume {path}")
        snaps, final = load_gcal_maps(path)
        frames = [MapFrame(m.iteration, m.preference, m.selectivity, None,
                           (f"SI vs final = {stability_index(m.preference, final.preference):.2f}",))
                  for m in [*snaps, final]]
        return cfg, info, frames
    frames = [_weights_frame(f, cfg) for f in files]
    if (path / "weights.npz").is_file():
        frames.append(_weights_frame(path / "weights.npz", cfg))
    frames.sort(key=lambda f: f.step)
    return cfg, info, frames


def render_frames(frames: Sequence[MapFrame], cfg: dict[str, Any], info: dict[str, Any],
                  progress: bool = False) -> list[np.ndarray]:
    """(FRAME_H, FRAME_W, 3) uint8 RGB images of ``frames``, drawn in one reused matplotlib figure."""
    import matplotlib.pyplot as plt

    from .viz.colour import colour_circle, orientation_rgb

    exp = cfg["experiment"]
    n_total = int(cfg["train"]["n_steps"])
    word = "iteration" if exp["model"] == "gcal" else "step"
    q_max = max(max(float(f.selectivity.max()) for f in frames), 1e-12)
    fig = plt.figure(figsize=(FRAME_W / 100, FRAME_H / 100), dpi=100)
    ax = fig.add_axes((0.06, 0.09, 0.88, 0.76))
    legend = fig.add_axes((0.005, 0.855, 0.14, 0.14))
    colour_circle(legend)
    H, W = frames[0].preference.shape
    image = ax.imshow(np.zeros((H, W, 3)), interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])
    sheet = {"som": f"SOM {H}x{W}", "elastic_net": f"elastic net {H}x{W}",
             "gcal": f"GCAL, central {H}x{W} of V1"}[exp["model"]]
    fig.text(0.56, 0.93, f"{info.get('name', exp.get('name'))}: {sheet}\nseed {info.get('seed', exp['seed'])}, "
             f"{info.get('arch', exp.get('arch'))}", ha="center", va="center", fontsize=11)
    caption = fig.text(0.5, 0.05, "", ha="center", va="center", fontsize=11, family="monospace")
    out: list[np.ndarray] = []
    bar = FrameProgress(progress, len(frames))
    try:
        for f in frames:
            image.set_data(orientation_rgb(f.preference, np.clip(f.selectivity / q_max, 0, 1)))
            contours = None
            if f.od is not None:
                contours = ax.contour(f.od - f.od.mean(), levels=[0.0], colors="black", linewidths=1.0)
            caption.set_text("   ".join((f"{word} {f.step:,} of {n_total:,}", *f.values)))
            fig.canvas.draw()
            out.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
            if contours is not None:
                contours.remove()
            bar.advance()
    finally:
        bar.close()
        plt.close(fig)
    return out


class FrameProgress:
    """A rich progress bar over frames (nothing when disabled)."""

    def __init__(self, enabled: bool, total: int):
        self.p = None
        if enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            self.p = Progress(TextColumn("[bold]frames"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
            self.p.start()
            self.task = self.p.add_task("frames", total=total)

    def advance(self) -> None:
        if self.p is not None:
            self.p.advance(self.task)

    def close(self) -> None:
        if self.p is not None:
            self.p.stop()


def animate_run(run_dir: str | Path, out: str | Path | None = None, fps: float = DEFAULT_FPS,
                progress: bool = False) -> dict[str, Any]:
    """Write the film of ``run_dir``'s map forming to ``out`` (default RUN_DIR/formation.gif)
    and its record ``<out>.json``; returns the record."""
    import cv2
    import matplotlib
    import PIL

    from .io import atomic_write_json, versions
    from .validation import check_number, check_output_file
    from .viz.video import check_video_codec, frame_format, write_frames

    path = Path(run_dir)
    out = path / "formation.gif" if out is None else Path(out)
    kind = frame_format(out, "--out")  # refused before any drawing
    check_output_file(out, "--out")
    fps = check_number(fps, "--fps", low=0.1, high=60.0)
    check_video_codec(out, (FRAME_W, FRAME_H), fps, "--out")  # before drawing a long film for nothing
    cfg, info, frames = formation_frames(path)
    images = render_frames(frames, cfg, info, progress=progress)
    n = write_frames(out, images, fps, "--out")
    exp = cfg["experiment"]
    record = {"command": "cortexsim animate", "run_dir": str(path.resolve()), "name": info.get("name", exp.get("name")),
              "model": exp["model"], "seed": info.get("seed", exp.get("seed")), "backend": info.get("arch", exp.get("arch")),
              "run_status": info.get("status"), "format": kind, "fps": fps, "frames": n,
              "steps": [f.step for f in frames], "captions": [list(f.values) for f in frames],
              "size_px": [int(images[0].shape[1]), int(images[0].shape[0])], "output": out.name, "config": cfg,
              "run_versions": info.get("versions"),
              "versions": {**versions(), "opencv": cv2.__version__, "pillow": PIL.__version__,
                           "matplotlib": matplotlib.__version__, "matplotlib_backend": matplotlib.get_backend()}}
    atomic_write_json(out.with_name(out.name + ".json"), record)
    return record


def cmd_animate(args: argparse.Namespace) -> int:
    rec = animate_run(args.run_dir, args.out, args.fps, progress=not args.quiet)
    out = Path(args.run_dir) / "formation.gif" if args.out is None else Path(args.out)
    print(f"wrote {out} ({rec['frames']} frames, {rec['model']} steps {rec['steps'][0]:,}-{rec['steps'][-1]:,}) "
          f"and {out.name}.json")
    return 0


def register(subparsers) -> None:
    """Add ``animate`` to the ``cortexsim`` subcommands."""
    a = subparsers.add_parser("animate", help="film a run's map forming from its snapshots (GIF or MP4)")
    a.add_argument("run_dir", help="a run folder written by 'cortexsim run' (SOM, elastic net or GCAL)")
    a.add_argument("--out", help="output file: .gif, .mp4 or .avi (default: RUN_DIR/formation.gif)")
    a.add_argument("--fps", type=float, default=DEFAULT_FPS, help=f"frames per second (default {DEFAULT_FPS:g})")
    a.add_argument("--quiet", action="store_true", help="no progress bar")
    a.set_defaults(func=cmd_animate)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``animate`` without the main `cortexsim` CLI (same error handling: one line, exit 2)."""
    from .errors import run_subcommands

    return run_subcommands(register, "films of a run's map forming", argv)
