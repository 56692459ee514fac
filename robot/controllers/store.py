"""Controller files (``.npz``): the learned state plus what made it (kind, preset, seed, versions)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cortexsim.errors import CortexsimError
from cortexsim.io import atomic_save_npz, load_npz, versions

FORMAT = "cortexsim-robot-controller/1"


def save_controller(path: str | Path, controller, settings: dict[str, Any], seed: int,
                    extra: dict[str, Any] | None = None) -> Path:
    """Write ``controller``'s state atomically; ``extra`` goes into the metadata (e.g. training progress)."""
    meta = {"format": FORMAT, "kind": controller.kind, "settings": settings, "seed": int(seed),
            "steps": int(controller.steps), "versions": versions(), **(extra or {})}
    arrays = {f"state_{k}": np.asarray(v) for k, v in controller.get_state().items()}
    return atomic_save_npz(path, meta=meta, **arrays)


def load_controller(path: str | Path, plant=None, generator=None):
    """(controller, meta) from a file written by :func:`save_controller`.

    ``plant`` (an :class:`~robot.controllers.plant.ArmPlant`) is built from the
    file's settings when not given; the returned controller predicts exactly
    what the saved one did.
    """
    from . import make_plant

    p = Path(path)
    if not p.is_file():
        raise CortexsimError(f"controller file not found: {p}")
    try:
        arrays, meta = load_npz(p)
    except (OSError, ValueError) as exc:
        raise CortexsimError(f"{p} is not a controller file: {exc}") from None
    if meta.get("format") != FORMAT:
        raise CortexsimError(f"{p} is not a controller file (format {meta.get('format')!r})")
    settings, seed = meta["settings"], int(meta["seed"])
    own_plant = plant is None
    plant = make_plant(settings, seed) if own_plant else plant
    try:
        controller = _empty_controller(settings, seed, plant)
        controller.set_state({k[len("state_"):]: v for k, v in arrays.items() if k.startswith("state_")})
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
