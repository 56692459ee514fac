"""The ``cortexsim`` command line.

    cortexsim run PRESET [--arch A] [--steps N] [--seed S] [--out DIR] [--quiet]
    cortexsim resume DIR [--arch A]
    cortexsim info                      # backends available here, versions
    cortexsim presets                   # the built-in presets, a line each
    cortexsim --version
    cortexsim analyse RUN_DIR / compare RUN_DIR...   (cortexsim.analysis.cli)
    cortexsim animate RUN_DIR [--out F.gif|.mp4]     (cortexsim.formation)
    cortexsim sweep PRESET --param PATH=a:b:n ...     (cortexsim.sweeps.cli)
    cortexsim robot demo|train|evaluate ...           (cortexsim.robot.cli)

Errors a user can cause (bad preset, missing backend, ...) print one line,
``error: <field>: <what is allowed>``, and exit with status 2; an
interrupted run exits with 130 after writing its checkpoint.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Callable, Sequence

from .errors import CortexsimError

# Subcommands contributed by other layers: name -> "module:function" where the
# function takes the subparsers object and registers its commands.  Imported
# lazily so that `cortexsim run` never pays for (or breaks on) ray or mujoco.
EXTENSIONS: dict[str, str] = {
    "analyse": "cortexsim.analysis.cli:register",       # analyse, compare
    "sweep": "cortexsim.sweeps.cli:register",           # sweep
    "robot": "cortexsim.cli:_register_robot",           # robot demo/train/evaluate
    "animate": "cortexsim.formation:register",          # animate (a film of the map forming)
}


def _register_robot(sub) -> None:
    """``cortexsim robot ...``: the robot package adds its commands under it."""
    from cortexsim.robot.cli import register

    r = sub.add_parser("robot", help="the simulated SoftArm: demo, train, evaluate")
    register(r.add_subparsers(dest="robot_command", required=True))


def _cmd_run(args: argparse.Namespace) -> int:
    from .presets import load_preset, with_overrides
    from .runner import start_run
    from .validation import check_output_folder

    cfg = load_preset(args.preset)
    changes = {}
    if args.arch is not None:
        changes["experiment.arch"] = args.arch
    if args.steps is not None:
        changes["train.n_steps"] = args.steps
    if args.seed is not None:
        changes["experiment.seed"] = args.seed
    if changes:
        cfg = with_overrides(cfg, **changes)
    out = Path(args.out) if args.out else Path("runs") / f"{cfg['experiment']['name']}-seed{cfg['experiment']['seed']}-{time.strftime('%Y%m%d-%H%M%S')}"
    check_output_folder(out)  # before Taichi starts, not at the first write
    run_dir = start_run(cfg, out, progress=not args.quiet)
    _report(run_dir)
    return 0


def _cmd_resume(args: argparse.Namespace) -> int:
    from .runner import resume_run

    _check_run_json(Path(args.run_dir))
    run_dir = resume_run(args.run_dir, progress=not args.quiet, arch=args.arch)
    _report(run_dir)
    return 0


def _check_run_json(run_dir: Path) -> None:
    """Refuse a run folder whose run.json is unreadable before resuming it.

    A missing run.json is fine: the run was killed before writing it, and
    resume_run starts the record afresh.
    """
    import json

    from .errors import ConfigError

    f = run_dir / "run.json"
    if not f.is_file():
        return
    try:
        info = json.loads(f.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:  # unreadable, not UTF-8, not JSON
        raise ConfigError(str(f), f"cannot be read as a run's record ({type(exc).__name__}); "
                                  "is this a folder written by `cortexsim run`?") from None
    if not isinstance(info, dict):
        raise ConfigError(str(f), "is not a run's record (not a JSON object)")


def _report(run_dir: Path) -> None:
    import json

    info = json.loads((run_dir / "run.json").read_text())
    m = info.get("final_metrics") or {}
    if "quantization_error" in m or not m:
        measures = f"quantization error {m.get('quantization_error')}, topographic error {m.get('topographic_error')}"
    else:  # GCAL: its measured map
        measures = ", ".join(f"{k} {v}" for k, v in m.items() if k not in ("step", "elapsed_s"))
    print(f"run complete: {run_dir}  (arch {info['arch']}, seed {info['seed']}, {info['step']} steps, "
          f"{info['elapsed_s']:.1f} s; {measures})")
    print(f"figure: {run_dir / 'map.png'}")


def _cmd_info(args: argparse.Namespace) -> int:
    from . import backend
    from .io import versions

    for k, v in versions().items():
        print(f"{k:>10}: {v}")
    print(f"{'archs':>10}: {', '.join(backend.available_archs())} (auto -> {backend.auto_arch()})")
    return 0


def _cmd_presets(args: argparse.Namespace) -> int:
    from .catalog import list_presets

    rows = list_presets()
    width = max(len(r.name) for r in rows)
    kind_width = max(len(r.kind) for r in rows)
    for r in rows:
        print(f"{r.name:<{width}}  {r.kind:<{kind_width}}  {r.description}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    from .backend import ARCH_NAMES

    p = argparse.ArgumentParser(prog="cortexsim", description="Topology-representing maps in brains and robots.")
    p.add_argument("--version", action="version", version=f"cortexsim {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="train a map from a preset into a run folder")
    r.add_argument("preset", help="a built-in preset's name (see `cortexsim presets`), e.g. "
                                  "v1_orientation_ocularity, or a TOML file")
    r.add_argument("--arch", choices=ARCH_NAMES, help="Taichi backend (default: the preset's)")
    r.add_argument("--steps", type=int, help="number of training steps (overrides train.n_steps)")
    r.add_argument("--seed", type=int, help="random seed (overrides experiment.seed)")
    r.add_argument("--out", help="run folder to create (default: runs/<name>-seed<S>-<time>)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)

    s = sub.add_parser("resume", help="continue an interrupted run from its last checkpoint")
    s.add_argument("run_dir")
    s.add_argument("--arch", choices=ARCH_NAMES)
    s.add_argument("--quiet", action="store_true")
    s.set_defaults(func=_cmd_resume)

    i = sub.add_parser("info", help="show versions and the backends available here")
    i.set_defaults(func=_cmd_info)

    ps = sub.add_parser("presets", help="list the built-in presets (usable by name wherever a preset is asked)")
    ps.set_defaults(func=_cmd_presets)

    import importlib

    for name, target in EXTENSIONS.items():
        mod, fn = target.split(":")
        try:
            register: Callable = getattr(importlib.import_module(mod), fn)
            register(sub)
        except ImportError as exc:  # a layer's library is missing: the others still work
            msg = f"{exc} (reinstall cortexsim: pip install -e .)"
            e = sub.add_parser(name, help=f"(unavailable: {msg})")
            e.set_defaults(func=lambda a, m=msg, n=name: _unavailable(n, m))
    return p


def _unavailable(name: str, msg: str) -> int:
    print(f"error: 'cortexsim {name}' is unavailable: {msg}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CortexsimError as exc:
        from .runner import RunInterrupted

        print(f"error: {exc}" if not isinstance(exc, RunInterrupted) else str(exc), file=sys.stderr)
        return 130 if isinstance(exc, RunInterrupted) else 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover  (python -m cortexsim.cli)
    sys.exit(main())
