"""The tail of the TRN positioning error on held-out targets: baseline against remedies (issue 16, part 0).

Protocol: trained controller files (``cortexsim robot train trn --steps 1000 --seed S``), each
evaluated as ``cortexsim robot evaluate FILE --targets N --seed T`` does -- the arm seeded T
(hysteresis, creep and drift as the preset has them), N targets of seed T, reached in turn so
that each movement starts where the last ended -- once per variant of the corrections'
settings (:data:`VARIANTS`), on the same files and targets.  The pixel error is Schulten &
Zeller's Fig. 11 quantity (the mean over the two cameras of the image distance between the
detected gripper and the target); the statistics are the mean and the 90th percentile over
the seen targets, pooled over the files.

One JSON per (file, variant) in ``--out`` (written atomically, reused when present), then
the table :func:`table`.  ``python -m cortexsim.robot.experiments.positioning_tail
--controller runs/s0/controller.npz --controller runs/s1/controller.npz --targets 50``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from cortexsim.errors import ConfigError
from cortexsim.io import atomic_write_json

#: Variants of the corrections of eq. [3]: controller settings laid over the file's.
VARIANTS: dict[str, dict[str, Any]] = {
    "baseline": {},
    "current": {"correction_jacobian": "current"},
    "current_k5": {"correction_jacobian": "current", "correction_average": 5},
    "secant": {"correction_update": "secant"},
    "box": {"correction_box": True},
    "secant_box": {"correction_update": "secant", "correction_box": True},
    "restart2": {"correction_restarts": 2},
    "restart2_box": {"correction_restarts": 2, "correction_box": True},
    "probe2": {"correction_probes": 2},
    "probe2_restart2": {"correction_probes": 2, "correction_restarts": 2},
}


def evaluate_file(path: str | Path, overrides: dict[str, Any], n_targets: int, target_seed: int) -> dict[str, Any]:
    """One controller file on ``n_targets`` targets of ``target_seed``, the arm seeded alike."""
    from ..controllers import make_plant, make_targets
    from ..controllers.evaluation import evaluate_controller
    from ..controllers.store import load_controller, read_controller_file
    _, meta = read_controller_file(path)
    settings = meta["settings"]
    plant, generator = make_plant(settings, target_seed), make_targets(settings)
    try:
        controller, _ = load_controller(path, plant=plant)
        controller.settings["controller"].update(overrides)
        return evaluate_controller(controller, plant, generator.sample(n_targets, seed=target_seed))
    finally:
        plant.close()
        generator.close()


def result_path(out: Path, label: str, variant: str, n_targets: int, target_seed: int) -> Path:
    return out / f"{label}_{variant}_t{target_seed}_n{n_targets}.json"


def run(controllers: dict[str, Path], variants: Sequence[str], n_targets: int, target_seed: int,
        out: Path, log=print) -> dict[tuple[str, str], dict[str, Any]]:
    """Evaluate every (file, variant), reusing results already in ``out``; keyed by (label, variant)."""
    for v in variants:
        if v not in VARIANTS:
            raise ConfigError("variants", f"must be among {', '.join(VARIANTS)}, got {v!r}")
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for label, path in controllers.items():
        for v in variants:
            f = result_path(out, label, v, n_targets, target_seed)
            if f.is_file():
                r = json.loads(f.read_text())
            else:
                r = evaluate_file(path, VARIANTS[v], n_targets, target_seed)
                r.update(controller=str(path), label=label, variant=v, target_seed=target_seed,
                         overrides=VARIANTS[v])
                atomic_write_json(f, r)
            log(f"{label} {v}: {r['mean_px']:.2f} px mean, {r['p90_px']:.2f} p90")
            results[(label, v)] = r
    return results


def pooled(results: Sequence[dict[str, Any]]) -> dict[str, float]:
    """Mean / p90 px over the seen targets, mean mm over all, lost count, of several runs together."""
    px = np.concatenate([np.asarray(r["errors_px"], np.float64) for r in results])
    mm = np.concatenate([np.asarray(r["errors_mm"], np.float64) for r in results])
    seen = px[np.isfinite(px)]
    return {"mean_px": float(seen.mean()), "p90_px": float(np.percentile(seen, 90)),
            "mean_mm": float(mm.mean()), "lost": int(px.size - seen.size), "n": int(px.size)}


def table(results: dict[tuple[str, str], dict[str, Any]]) -> str:
    """Markdown: one row per variant, one column per file and the pooled one (mean / p90 px, mean mm)."""
    labels = list(dict.fromkeys(k[0] for k in results))
    variants = list(dict.fromkeys(k[1] for k in results))
    cell = (lambda s: f"{s['mean_px']:.2f} / {s['p90_px']:.2f} px, {s['mean_mm']:.1f} mm"
            + (f" ({s['lost']} lost)" if s["lost"] else ""))
    rows = ["| variant | " + " | ".join(labels) + " | pooled |", "|---" * (len(labels) + 2) + "|"]
    for v in variants:
        runs = [results[(lab, v)] for lab in labels if (lab, v) in results]
        cells = [cell(pooled([results[(lab, v)]])) if (lab, v) in results else "–" for lab in labels]
        rows.append(f"| {v} | " + " | ".join(cells) + f" | {cell(pooled(runs))} |")
    return "\n".join(rows)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--controller", action="append", required=True, metavar="FILE",
                    help="a trained controller file (repeat: one per training seed)")
    ap.add_argument("--variants", nargs="+", default=["baseline", "restart2"], choices=list(VARIANTS))
    ap.add_argument("--targets", type=int, default=50)
    ap.add_argument("--target-seed", type=int, default=31337)
    ap.add_argument("--out", type=Path, default=Path("runs/positioning_tail"))
    ap.add_argument("--quick", action="store_true", help="smoke run: 2 targets")
    a = ap.parse_args(argv)
    files = {Path(f).parent.name or Path(f).stem: Path(f) for f in a.controller}
    if len(files) < len(a.controller):
        files = {f"c{i}": Path(f) for i, f in enumerate(a.controller)}
    n = 2 if a.quick else a.targets
    if n < 1:
        raise ConfigError("targets", f"must be >= 1, got {n}")
    results = run(files, a.variants, n, a.target_seed, a.out)
    print(f"{n} targets of seed {a.target_seed}")
    print(table(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
