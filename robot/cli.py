"""``cortexsim robot demo``: move the arm through random pressures, record the cameras.

The lead's CLI calls :func:`register` with the ``add_subparsers()`` object of
its ``robot`` command.  Standalone: ``python -m robot.cli demo --out demo.png``.
An output ending in ``.png`` is an image strip (one row per move: both
cameras, detected gripper marked); ``.mp4``/``.avi`` a video of the motion.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cortexsim.errors import CortexsimError

from .scene import DEFAULT_PRESET


def register(subparsers: argparse._SubParsersAction) -> None:
    demo = subparsers.add_parser("demo", help="move the SoftArm through random pressures and "
                                              "write what the cameras see")
    demo.add_argument("--preset", default=str(DEFAULT_PRESET), help="TOML preset (default: %(default)s)")
    demo.add_argument("--seed", type=int, default=0, help="random seed for pressures and drift")
    demo.add_argument("--moves", type=int, default=6, help="number of random pressure commands")
    demo.add_argument("--move-time", type=float, default=2.0, help="simulated seconds per move")
    demo.add_argument("--out", default="robot_demo.png", help=".png image strip or .mp4/.avi video")
    demo.add_argument("--fps", type=int, default=10, help="video frame rate (simulated time)")
    demo.set_defaults(func=run_demo)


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
    from rich.progress import Progress

    import cv2

    from .arm import SoftArm
    from .output import write_atomic, write_sidecar

    try:
        if args.moves < 1 or args.move_time <= 0 or args.fps < 1:
            raise CortexsimError("--moves, --move-time and --fps must be positive")
        out = Path(args.out)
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m robot.cli", description="SoftArm robot world")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
