"""Training runs with checkpoints and resume (``cortexsim robot train``).

A run directory holds ``checkpoint.npz`` (written atomically every
``checkpoint_every`` trials and on Ctrl-C) and, at the end, ``controller.npz``.
The trial stream is seeded per trial (target ``k`` and the exploration noise
of trial ``k`` depend only on the seed and ``k``), so a resumed run sees the
same targets as an uninterrupted one.  The arm itself is not checkpointed: a
resumed run continues on a freshly reset arm (its drift and hysteresis
state start over), as after a restart of the real system.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from cortexsim.errors import CortexsimError
from cortexsim.io import load_npz

from . import build_controller, make_plant, make_targets
from .store import load_controller, save_controller

CHECKPOINT = "checkpoint.npz"
FINAL = "controller.npz"

Progress = Callable[[int, int, float], None]


def trial_rngs(seed: int, k: int) -> tuple[np.random.Generator, np.random.Generator]:
    """(target stream, exploration stream) of trial k."""
    return np.random.default_rng([seed, 11, k]), np.random.default_rng([seed, 12, k])


def train(settings: dict[str, Any] | None, steps: int | None, seed: int, out_dir: str | Path,
          checkpoint_every: int = 50, resume: bool = False, progress: Progress | None = None) -> Path:
    """Train (or resume) a controller for ``steps`` trials in total; returns the final file's path."""
    out = Path(out_dir)
    ckpt = out / CHECKPOINT
    log: list[float] = []
    if resume:
        if not ckpt.is_file():
            raise CortexsimError(f"--resume: no {CHECKPOINT} in {out}")
        _, meta = load_npz(ckpt)
        settings, seed = meta["settings"], int(meta["seed"])
        steps = int(meta["total_steps"]) if steps is None else steps
        done, log = int(meta["trials_done"]), list(meta.get("trial_errors_px", []))
    else:
        if settings is None or steps is None:
            raise CortexsimError("train: a controller preset and --steps are needed (or --resume DIR)")
        done = 0
    if steps < 0:
        raise CortexsimError(f"--steps must be >= 0, got {steps}")
    plant = make_plant(settings, seed + done)
    generator = make_targets(settings)
    try:
        if resume:
            controller, _ = load_controller(ckpt, plant=plant)
        else:
            controller = build_controller(settings, seed, plant, generator)

        def checkpoint(path: Path) -> None:
            save_controller(path, controller, settings, seed,
                            {"trials_done": done, "total_steps": steps, "trial_errors_px": log})

        try:
            while done < steps:
                target_rng, explore_rng = trial_rngs(seed, done)
                target_px, _ = generator.draw(target_rng)
                reach = controller.train_trial(plant, target_px, explore_rng)
                log.append(reach.final_error_px)
                done += 1
                if progress is not None:
                    progress(done, steps, reach.final_error_px)
                if done % checkpoint_every == 0:
                    checkpoint(ckpt)
        except KeyboardInterrupt:
            checkpoint(ckpt)
            raise
        checkpoint(ckpt)
        final = out / FINAL
        checkpoint(final)
        return final
    finally:
        plant.close()
        generator.close()
