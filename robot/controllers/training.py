"""Training runs with checkpoints and resume (``cortexsim robot train``).

A run directory holds ``checkpoint.npz`` (written atomically every
``checkpoint_every`` trials and on Ctrl-C) and, at the end, ``controller.npz``.
The trial stream is seeded per trial (target ``k`` and the exploration noise
of trial ``k`` depend only on the seed and ``k``), and a checkpoint holds the
whole world besides the controller: the arm's physical state (MuJoCo's
integration state -- joint angles and velocities, valve lag and creep --, the
hysteresis sliders, the drift's gains and random generator; see
:meth:`cortexsim.robot.arm.SoftArm.get_state`) and the plant's movement count.  So a run
interrupted and resumed gives the same controller, bit for bit, as one that
ran through (same seed and backend).  What is written is always the state at
the end of the last *completed* trial, also on Ctrl-C in the middle of a trial
(that trial is redone on resume).  A checkpoint without a world (written
before this format) resumes on a freshly reset arm.  A hard kill (SIGKILL)
loses the trials since the last checkpoint and nothing else; a write the
system refuses (full disk, read-only folder) stops training with one line
naming the file and the trial of the checkpoint still intact.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from cortexsim.errors import CortexsimError
from cortexsim.io import OutputError, folder_lock, load_npz, remove_stale_temps

from . import build_controller, make_plant, make_targets
from .store import load_controller, load_world, save_state

CHECKPOINT = "checkpoint.npz"
FINAL = "controller.npz"

Progress = Callable[[int, int, float], None]


def trial_rngs(seed: int, k: int) -> tuple[np.random.Generator, np.random.Generator]:
    """(target stream, exploration stream) of trial k."""
    return np.random.default_rng([seed, 11, k]), np.random.default_rng([seed, 12, k])


def checkpoint_note(out: Path) -> str:
    """What a refused write leaves behind, read back from disk so that the claim is checked."""
    try:
        _, meta = load_npz(out / CHECKPOINT)
        kept = f"the last checkpoint (trial {int(meta['trials_done'])}) is intact"
    except Exception:  # missing or unreadable alike: there is nothing to promise
        return "no checkpoint was written yet; train again once the folder can be written"
    return f"{kept}; once the folder can be written, continue with: cortexsim robot train --resume {out}"


def train(settings: dict[str, Any] | None, steps: int | None, seed: int, out_dir: str | Path,
          checkpoint_every: int = 50, resume: bool = False, progress: Progress | None = None) -> Path:
    """Train (or resume) a controller for ``steps`` trials in total; returns the final file's path.

    Refuses (:class:`cortexsim.io.FolderBusy`) while another process trains in ``out_dir``.
    """
    out = Path(out_dir)
    if resume and not (out / CHECKPOINT).is_file():
        raise CortexsimError(f"--resume: no {CHECKPOINT} in {out}")
    try:
        with folder_lock(out):
            return _train(settings, steps, seed, out, checkpoint_every, resume, progress)
    except OutputError as exc:
        raise exc.noted(checkpoint_note(out)) from exc


def _train(settings: dict[str, Any] | None, steps: int | None, seed: int, out: Path, checkpoint_every: int,
           resume: bool, progress: Progress | None) -> Path:
    ckpt = out / CHECKPOINT
    log: list[float] = []
    world = None
    if resume:
        _, meta = load_npz(ckpt)
        settings, seed = meta["settings"], int(meta["seed"])
        steps = int(meta["total_steps"]) if steps is None else steps
        done, log = int(meta["trials_done"]), list(meta.get("trial_errors_px", []))
        world = load_world(ckpt)
        remove_stale_temps(out)  # half-written files of a hard kill
    else:
        if settings is None or steps is None:
            raise CortexsimError("train: a controller preset and --steps are needed (or --resume DIR)")
        done = 0
    if steps < 0:
        raise CortexsimError(f"--steps must be >= 0, got {steps}")
    # Without a stored world (an old checkpoint) the arm restarts fresh, seeded by the progress.
    plant = make_plant(settings, seed if world is not None or not resume else seed + done)
    generator = make_targets(settings)
    try:
        if resume:
            controller, _ = load_controller(ckpt, plant=plant)
            if world is not None:
                plant.arm.set_state(world)
                plant.n_moves = int(meta.get("plant_moves", plant.n_moves))
        else:
            controller = build_controller(settings, seed, plant, generator)

        def snapshot() -> dict[str, Any]:
            """Everything a checkpoint holds, taken at the end of a completed trial."""
            return {"state": controller.get_state(), "steps": controller.steps, "world": plant.arm.get_state(),
                    "extra": {"trials_done": done, "total_steps": steps, "trial_errors_px": list(log),
                              "plant_moves": plant.n_moves}}

        def write(path: Path, snap: dict[str, Any]) -> None:
            save_state(path, controller.kind, snap["state"], snap["steps"], settings, seed, snap["extra"],
                       snap["world"])

        last = snapshot()
        try:
            while done < steps:
                target_rng, explore_rng = trial_rngs(seed, done)
                target_px, _ = generator.draw(target_rng)
                reach = controller.train_trial(plant, target_px, explore_rng)
                log.append(reach.final_error_px)
                done += 1
                last = snapshot()
                if progress is not None:
                    progress(done, steps, reach.final_error_px)
                if done % checkpoint_every == 0:
                    write(ckpt, last)
        except KeyboardInterrupt:
            write(ckpt, last)
            raise
        write(ckpt, last)
        final = out / FINAL
        write(final, last)
        return final
    finally:
        plant.close()
        generator.close()
