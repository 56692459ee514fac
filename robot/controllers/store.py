"""Controller files (``.npz``): the learned state plus what made it (kind, preset, seed, versions).

A file may also hold the *world* the controller was trained in
(:meth:`robot.arm.SoftArm.get_state` of its arm, arrays ``world_*``): a
training checkpoint carries it so that a resumed run continues on the same arm
state, bit for bit (:mod:`robot.controllers.training`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cortexsim.errors import CortexsimError
from cortexsim.io import atomic_save_npz, load_npz, versions

FORMAT = "cortexsim-robot-controller/1"
_STATE, _WORLD = "state_", "world_"


def save_state(path: str | Path, kind: str, state: dict[str, Any], steps: int, settings: dict[str, Any],
               seed: int, extra: dict[str, Any] | None = None,
               world: dict[str, np.ndarray] | None = None) -> Path:
    """Write a controller state (from ``get_state``) atomically, with its provenance.

    ``extra`` goes into the metadata (e.g. training progress); ``world`` (the arm's
    :meth:`~robot.arm.SoftArm.get_state`) is stored beside the controller's arrays.
    """
    meta = {"format": FORMAT, "kind": kind, "settings": settings, "seed": int(seed),
            "steps": int(steps), "versions": versions(), "has_world": world is not None, **(extra or {})}
    arrays = {f"{_STATE}{k}": np.asarray(v) for k, v in state.items()}
    arrays.update({f"{_WORLD}{k}": np.asarray(v) for k, v in (world or {}).items()})
    return atomic_save_npz(path, meta=meta, **arrays)


def save_controller(path: str | Path, controller, settings: dict[str, Any], seed: int,
                    extra: dict[str, Any] | None = None, world: dict[str, np.ndarray] | None = None) -> Path:
    """Write ``controller``'s state atomically; ``extra`` goes into the metadata (e.g. training progress)."""
    return save_state(path, controller.kind, controller.get_state(), controller.steps, settings, seed,
                      extra, world)


def _read(p: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    if not p.is_file():
        raise CortexsimError(f"controller file not found: {p}")
    try:
        arrays, meta = load_npz(p)
    except (OSError, ValueError) as exc:
        raise CortexsimError(f"{p} is not a controller file: {exc}") from None
    if meta.get("format") != FORMAT:
        raise CortexsimError(f"{p} is not a controller file (format {meta.get('format')!r})")
    return arrays, meta


def load_world(path: str | Path) -> dict[str, np.ndarray] | None:
    """The arm state stored with a controller file, or None (files without one, e.g. older checkpoints)."""
    arrays, _ = _read(Path(path))
    world = {k[len(_WORLD):]: v for k, v in arrays.items() if k.startswith(_WORLD)}
    return world or None


def load_controller(path: str | Path, plant=None, generator=None):
    """(controller, meta) from a file written by :func:`save_controller`.

    ``plant`` (an :class:`~robot.controllers.plant.ArmPlant`) is built from the
    file's settings when not given; the returned controller predicts exactly
    what the saved one did.  The stored world, if any, is not applied here
    (:func:`load_world`).
    """
    from . import make_plant

    p = Path(path)
    arrays, meta = _read(p)
    settings, seed = meta["settings"], int(meta["seed"])
    own_plant = plant is None
    plant = make_plant(settings, seed) if own_plant else plant
    try:
        controller = _empty_controller(settings, seed, plant)
        controller.set_state({k[len(_STATE):]: v for k, v in arrays.items() if k.startswith(_STATE)})
    finally:
        if own_plant:
            plant.close()
    return controller, meta


def _empty_controller(settings: dict[str, Any], seed: int, plant):
    """A controller of the right kind and shape, to be overwritten by set_state (no target draws)."""
    from .settings import pressure_box

    kind = settings["controller"]["kind"]
    if kind == "trn":
        from .trn import TRNController
        return TRNController(settings, plant.n_outputs, np.zeros((2, 4)), pressure_box(settings), seed)
    from . import build_controller
    return build_controller(settings, seed, plant)
