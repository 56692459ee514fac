"""``cortexsim robot demo | train | evaluate``: the SoftArm world and its learned controllers.

``demo`` moves the arm through random pressures and records the cameras;
``demo --controller FILE|trn|kohonen|dls`` films a controller reaching seeded targets
(:mod:`cortexsim.robot.demo_video`: target, detected gripper, trail, errors per move).
``train CONTROLLER`` trains a controller (``trn``, ``kohonen``, ``dls`` or a
``scenes/robot_*.toml`` preset) with checkpoints; ``train --resume DIR``
continues one.  ``evaluate FILE`` measures a saved controller (or an untrained
one from a preset) on seeded targets (docs/robot_learning.md).

The `cortexsim` command (cortexsim/cli.py) calls :func:`register` with the ``add_subparsers()`` object of
its ``robot`` command.  Standalone: ``python -m cortexsim.robot.cli demo --out demo.png``.
An output ending in ``.png`` is an image strip (one row per move: both
cameras, detected gripper marked); ``.mp4``/``.avi`` a video of the motion (with ``--controller``
also ``.gif``, an animation).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cortexsim.errors import CortexsimError
from cortexsim.validation import MAX_COUNT, check_int, check_number, check_output_file, check_output_folder

from .scene import DEFAULT_PRESET

# Upper bounds of the demo's options: beyond them a demo is no demo but hours of simulation.
MAX_DEMO_MOVES, MAX_MOVE_TIME_S, MAX_FPS = 10_000, 60.0, 240
# Evaluation simulates every target: a million is already days.
MAX_TARGETS = 1_000_000


def register(subparsers: argparse._SubParsersAction) -> None:
    demo = subparsers.add_parser("demo", help="move the SoftArm through random pressures (or watch a "
                                              "controller reach: --controller) and write what the cameras see")
    demo.add_argument("--controller", default=None,
                      help="film this controller reaching targets: a controller .npz (from train), or "
                           "trn, kohonen, dls or a preset (.toml) for an untrained one")
    demo.add_argument("--targets", type=int, default=3, help="with --controller: targets to reach")
    demo.add_argument("--preset", default=str(DEFAULT_PRESET), help="TOML preset (default: %(default)s)")
    demo.add_argument("--seed", type=int, default=0, help="random seed for pressures (or targets) and drift")
    demo.add_argument("--moves", type=int, default=6, help="number of random pressure commands")
    demo.add_argument("--move-time", type=float, default=2.0, help="simulated seconds per move")
    demo.add_argument("--out", default="robot_demo.png", help=".png image strip, .gif animation or "
                                                              ".mp4/.avi video")
    demo.add_argument("--fps", type=int, default=10, help="video frame rate (simulated time)")
    demo.set_defaults(func=run_demo)

    train = subparsers.add_parser("train", help="train a visuo-motor controller of the SoftArm")
    train.add_argument("controller", nargs="?", help="trn, kohonen, dls or a controller preset (.toml)")
    train.add_argument("--steps", type=int, default=None, help="learning trials (default: the preset's n_steps)")
    train.add_argument("--seed", type=int, default=0, help="seed of targets, exploration, initial map and drift")
    train.add_argument("--out", default=None, help="run directory (default: runs/robot_<kind>_s<seed>)")
    train.add_argument("--resume", metavar="DIR", default=None, help="continue the run in DIR from its checkpoint (controller and arm state: the same result as an uninterrupted run)")
    train.add_argument("--checkpoint-every", type=int, default=50, help="trials between checkpoints")
    train.set_defaults(func=run_train)

    ev = subparsers.add_parser("evaluate", help="positioning error of a controller on seeded targets")
    ev.add_argument("controller_file", help="a controller .npz (from train), or a preset for an untrained one")
    ev.add_argument("--targets", type=int, default=50, help="number of targets")
    ev.add_argument("--seed", type=int, default=12345, help="seed of the target set and the arm's drift")
    ev.add_argument("--average", type=int, default=None, help="TRN: average this many units' responses")
    ev.add_argument("--json", action="store_true", help="print one JSON object")
    ev.set_defaults(func=run_evaluate)


def _settings_from(name: str):
    from .controllers.settings import KINDS, load_settings, preset_path
    return load_settings(preset_path(name) if name in KINDS else name)


def run_train(args: argparse.Namespace) -> int:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from .controllers.training import train

    try:
        check_int(args.checkpoint_every, "--checkpoint-every", 1, MAX_COUNT)
        check_int(args.seed, "--seed", 0, MAX_COUNT)
        if args.steps is not None:
            check_int(args.steps, "--steps", 0, MAX_COUNT)
        if args.resume is not None:
            settings, out = None, Path(args.resume)
        else:
            if args.controller is None:
                raise CortexsimError("train: name a controller (trn, kohonen, dls or a preset) or --resume DIR")
            settings = _settings_from(args.controller)
            kind = settings["controller"]["kind"]
            out = check_output_folder(args.out or f"runs/robot_{kind}_s{args.seed}")
        steps = args.steps
        if steps is None and settings is not None:
            steps = 0 if settings["controller"]["kind"] == "dls" else settings["controller"]["n_steps"]
        columns = (TextColumn("[bold]training"), BarColumn(), MofNCompleteColumn(),
                   TextColumn("last trial {task.fields[err]}"), TimeRemainingColumn())
        with Progress(*columns) as progress:
            task = progress.add_task("train", total=steps or 1, err="-")

            def report(done: int, total: int, err: float) -> None:
                progress.update(task, completed=done, total=total, err=f"{err:.2f} px")

            try:
                final = train(settings, steps, args.seed, out, args.checkpoint_every, args.resume is not None,
                              report)
            except KeyboardInterrupt:
                progress.stop()
                print(f"interrupted: checkpoint written to {out / 'checkpoint.npz'}; "
                      f"continue with `cortexsim robot train --resume {out}`", file=sys.stderr)
                return 130
        print(f"wrote {final}")
        return 0
    except CortexsimError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


def run_evaluate(args: argparse.Namespace) -> int:
    import json

    from .controllers.evaluation import evaluate_controller
    from .controllers.store import open_controller

    try:
        check_int(args.targets, "--targets", 1, MAX_TARGETS)
        check_int(args.seed, "--seed", 0, MAX_COUNT)
        if args.average is not None:
            check_int(args.average, "--average", 1, MAX_COUNT)
        path = Path(args.controller_file)
        controller, settings, plant, generator, steps = open_controller(args.controller_file, args.seed)
        try:
            targets = generator.sample(args.targets, seed=args.seed)
            options = {} if args.average is None else {"n_average": args.average}
            if options and controller.kind != "trn":
                raise CortexsimError("--average applies to the trn controller only")
            result = evaluate_controller(controller, plant, targets, **options)
        finally:
            plant.close()
            generator.close()
        result.update({"controller": str(path), "kind": controller.kind, "training_steps": steps,
                       "seed": args.seed})
        if args.json:
            print(json.dumps(result))
        else:
            print(f"{controller.kind} controller ({steps} training steps), {result['n_targets']} targets "
                  f"(seed {args.seed}), {result['n_unseen']} lost by the cameras")
            print(f"  error px: mean {result['mean_px']:.2f}  median {result['median_px']:.2f}  "
                  f"p90 {result['p90_px']:.2f}")
            print(f"  error mm: mean {result['mean_mm']:.1f}  median {result['median_mm']:.1f}  "
                  f"p90 {result['p90_mm']:.1f}  ({result['mean_percent_of_workspace']:.1f} % of the "
                  f"{result['workspace_mm']:.0f} mm workspace)")
            print(f"  corrective steps: mean {result['mean_corrections']:.2f}")
        return 0
    except CortexsimError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


def _mark(frame: np.ndarray, u: float, v: float) -> np.ndarray:
    import cv2
    out = frame.copy()
    if np.isfinite(u) and np.isfinite(v):
        # Pixel-centre convention: the centre of pixel j is j + 0.5.
        c = (int(round(u - 0.5)), int(round(v - 0.5)))
        cv2.drawMarker(out, c, (0, 255, 0), cv2.MARKER_CROSS, 14, 1)
    return out


def _panel(obs: dict) -> np.ndarray:
    px = obs["gripper_px"]
    return np.hstack([_mark(obs["images"][0], px[0], px[1]), _mark(obs["images"][1], px[2], px[3])])


def run_demo(args: argparse.Namespace) -> int:
    if args.controller is not None:
        return run_reach_demo(args)
    from rich.progress import Progress

    import cv2

    from .arm import SoftArm
    from .output import write_atomic, write_sidecar

    try:
        check_int(args.moves, "--moves", 1, MAX_DEMO_MOVES)
        check_number(args.move_time, "--move-time", 0.0, MAX_MOVE_TIME_S, low_open=True)
        check_int(args.fps, "--fps", 1, MAX_FPS)
        check_int(args.seed, "--seed", 0, MAX_COUNT)
        out = check_output_file(args.out)
        video = out.suffix.lower() in (".mp4", ".avi")
        if not video and out.suffix.lower() != ".png":
            raise CortexsimError(f"--out: use a .png (image strip) or .mp4/.avi (video), got {out.name}")
        arm = SoftArm(args.preset)
        arm.reset(args.seed)
        rng = np.random.default_rng(args.seed)
        low, high = arm.pressure_range
        n = len(arm.driven_joints)
        rows, frames, commands = [], [], []
        with Progress() as progress:
            task = progress.add_task("SoftArm demo", total=args.moves)
            for _ in range(args.moves):
                mean = rng.uniform(low + 0.3 * (high - low), low + 0.7 * (high - low), n)
                diff = rng.uniform(-1.0, 1.0, n) * 2 * np.minimum(mean - low, high - mean)
                arm.command(None if arm.fixed_compliance else mean, diff)
                commands.append({"mean": mean.tolist(), "difference": diff.tolist()})
                if video:
                    for _ in range(max(1, int(round(args.move_time * args.fps)))):
                        arm.step(1.0 / args.fps)
                        frames.append(_panel(arm.observe()))
                else:
                    arm.step(args.move_time)
                    rows.append(_panel(arm.observe()))
                progress.advance(task)
        arm.close()

        def write(tmp: Path) -> None:
            if video:
                fourcc = cv2.VideoWriter_fourcc(*("mp4v" if out.suffix.lower() == ".mp4" else "MJPG"))
                h, w = frames[0].shape[:2]
                writer = cv2.VideoWriter(str(tmp), fourcc, args.fps, (w, h))
                if not writer.isOpened():
                    raise CortexsimError(f"OpenCV cannot write {out.suffix} video here; use --out x.png")
                for f in frames:
                    writer.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
                writer.release()
            elif not cv2.imwrite(str(tmp), cv2.cvtColor(np.vstack(rows), cv2.COLOR_RGB2BGR)):
                raise CortexsimError(f"could not write {out}")

        write_atomic(out, write)
        write_sidecar(out, {"command": "robot demo", "preset": str(Path(args.preset).resolve()),
                            "seed": args.seed, "moves": args.moves, "move_time": args.move_time,
                            "pressure_commands": commands})
        print(f"wrote {out} ({'video' if video else 'image strip'}, {args.moves} moves)")
        return 0
    except CortexsimError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


def run_reach_demo(args: argparse.Namespace) -> int:
    """``demo --controller``: film the controller reaching ``--targets`` targets (demo_video)."""
    from .demo_video import output_format, reach_demo

    try:
        check_int(args.targets, "--targets", 1, MAX_DEMO_MOVES)
        check_int(args.fps, "--fps", 1, MAX_FPS)
        check_int(args.seed, "--seed", 0, MAX_COUNT)
        out = check_output_file(args.out)
        output_format(out)
        rec = reach_demo(args.controller, args.targets, args.seed, out, args.fps)
        finals = ", ".join(f"{e:.2f}" for e in rec["final_error_px"])
        print(f"wrote {out} ({rec['format']}, {rec['frames']} frames, {len(rec['moves'])} moves; "
              f"{rec['kind']} final errors px: {finals})")
        return 0
    except CortexsimError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cortexsim.robot.cli", description="SoftArm robot world")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
