"""``cortexsim sweep``: run a parameter grid of a preset as Ray tasks.

    cortexsim sweep PRESET --param PATH=start:stop:n [--param ...] [--seeds K]
                    [--address ray://HOST:PORT|auto] [--out DIR] [--arch A]
                    [--num-cpus N] [--gpus-per-task G] [--table csv|parquet] [--quiet]
    cortexsim sweep SWEEP_DIR          # resume: rerun only missing or failed points

Running the same command with the same ``--out`` again also resumes.  Exit
status 0 when every point is complete, 1 when some failed (their errors are
printed and kept in the table; rerun to retry them), 2 for bad input.
Standalone: ``python -m cortexsim.sweeps.cli sweep ...``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

from ..errors import CortexsimError
from .grid import PARAM_FORM, parse_param


#: More runs than this in one sweep is a typo, not a plan (and the grid is built in memory).
MAX_POINTS = 100_000


def _check_options(args: argparse.Namespace) -> None:
    """Refuse bad option values before a preset is read or Ray is started."""
    from ..errors import ConfigError
    from ..validation import check_int, check_number, check_output_folder

    check_int(args.seeds, "--seeds", 1, MAX_POINTS)
    if args.num_cpus is not None:
        check_int(args.num_cpus, "--num-cpus", 1, 100_000)
    check_number(args.gpus_per_task, "--gpus-per-task", 0.0, 1024.0, low_open=True)
    if args.out is not None:
        check_output_folder(args.out)
    for spec in args.param:  # a range's n, before parse_param allocates its values
        n = spec.partition("=")[2].rsplit(":", 1)[-1].strip() if spec.count(":") == 2 else ""
        if n.isdigit() and int(n) > MAX_POINTS:
            raise ConfigError("--param", f"{spec!r}: n must be at most {MAX_POINTS}")


def _cmd_sweep(args: argparse.Namespace) -> int:
    from ..errors import ConfigError
    from .engine import resume_sweep, run_sweep

    _check_options(args)
    common = dict(address=args.address, num_cpus=args.num_cpus, arch=args.arch,
                  gpus_per_task=args.gpus_per_task, progress=not args.quiet)
    target = Path(args.preset)
    if target.is_dir():
        if args.param:
            from ..errors import ConfigError

            raise ConfigError("--param", f"{target} is a sweep folder to resume; its grid is fixed, drop --param")
        res = resume_sweep(target, **common)
    else:
        from ..presets import load_preset

        cfg = load_preset(target)
        if not args.param:
            from ..errors import ConfigError

            raise ConfigError("--param", f"give at least one; allowed: {PARAM_FORM}")
        axes = [parse_param(s) for s in args.param]
        n_points = args.seeds
        for a in axes:
            n_points *= len(a.values)
        if n_points > MAX_POINTS:
            raise ConfigError("--param", f"the grid has {n_points} runs (with --seeds); at most {MAX_POINTS}")
        out = Path(args.out) if args.out else Path("sweeps") / f"{cfg['experiment']['name']}-{time.strftime('%Y%m%d-%H%M%S')}"
        res = run_sweep(cfg, axes, args.seeds, out, table=args.table, **common)
    n_ok = sum(r.get("status") == "complete" for r in res.rows)
    print(f"sweep: {n_ok}/{len(res.rows)} points complete ({res.n_ran} run now); table: {res.table}")
    for r in res.failed:
        print(f"failed: {r['key']}: {r['error']}", file=sys.stderr)
    if res.failed:
        print(f"rerun to retry the failed points: cortexsim sweep {res.sweep_dir}", file=sys.stderr)
    return 0 if res.ok else 1


def register(subparsers) -> None:
    """Add the ``sweep`` subcommand to the main CLI's subparsers."""
    from ..backend import ARCH_NAMES

    s = subparsers.add_parser("sweep", help="run a parameter grid of a preset as Ray tasks (resumable)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("preset", help="a built-in preset (e.g. phase_buckling), a TOML file, or a sweep folder to resume")
    s.add_argument("--param", action="append", default=[], metavar="PATH=start:stop:n",
                   help=f"a swept field, repeatable: {PARAM_FORM}")
    s.add_argument("--seeds", type=int, default=1, metavar="K", help="seeds per point: experiment.seed + 0..K-1")
    s.add_argument("--address", default=None,
                   help="Ray cluster: ray://HOST:PORT or auto (default: start a local one for this sweep)")
    s.add_argument("--out", help="sweep folder (default: sweeps/<name>-<time>); an existing one is resumed")
    s.add_argument("--arch", choices=ARCH_NAMES, help="Taichi backend for every task (GPU ones ask Ray for GPUs)")
    s.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local cluster (default: all)")
    s.add_argument("--gpus-per-task", type=float, default=1.0, help="GPUs a GPU task asks Ray for (default 1)")
    s.add_argument("--table", choices=("csv", "parquet"), default="csv", help="results table format")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=_cmd_sweep)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m cortexsim.sweeps.cli")
    register(p.add_subparsers(dest="command", required=True))
    args = p.parse_args(argv)
    try:
        return int(args.func(args))
    except CortexsimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted; rerun the same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
