"""Controller files (``.npz``): the learned state plus what made it (kind, preset, seed, versions).

A file may also hold the *world* the controller was trained in
(:meth:`cortexsim.robot.arm.SoftArm.get_state` of its arm, arrays ``world_*``): a
training checkpoint carries it so that a resumed run continues on the same arm
state, bit for bit (:mod:`cortexsim.robot.controllers.training`).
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
    :meth:`~cortexsim.robot.arm.SoftArm.get_state`) is stored beside the controller's arrays.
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


def read_controller_file(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """(arrays, meta) of a controller file, or one clear error saying what the file is instead."""
    p = Path(path)
    if p.is_dir():
        raise CortexsimError(f"{p} is a folder, not a controller file (a run folder holds controller.npz)")
    if not p.is_file():
        raise CortexsimError(f"controller file not found: {p}")
    try:
        arrays, meta = load_npz(p)
    except Exception as exc:  # zipfile, pickle and JSON errors alike: the file is not ours
        raise CortexsimError(f"{p} is not a controller file (not a readable .npz: {type(exc).__name__})") from None
    if meta.get("format") != FORMAT:
        if "weights" in arrays:
            what = "a map's weights (from `cortexsim run`)"
        else:
            what = f"format {meta.get('format')!r}"
        raise CortexsimError(f"{p} is {what}, not a controller file: give the controller.npz "
                             "written by `cortexsim robot train`")
    return arrays, meta


def load_world(path: str | Path) -> dict[str, np.ndarray] | None:
    """The arm state stored with a controller file, or None (files without one, e.g. older checkpoints)."""
    arrays, _ = read_controller_file(Path(path))
    world = {k[len(_WORLD):]: v for k, v in arrays.items() if k.startswith(_WORLD)}
    return world or None


def load_controller(path: str | Path, plant=None, generator=None):
    """(controller, meta) from a file written by :func:`save_controller`.

    ``plant`` (an :class:`~cortexsim.robot.controllers.plant.ArmPlant`) is built from the
    file's settings when not given; the returned controller predicts exactly
    what the saved one did.  The stored world, if any, is not applied here
    (:func:`load_world`).
    """
    from . import make_plant

    p = Path(path)
    arrays, meta = read_controller_file(p)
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


def open_controller(spec: str, plant_seed: int):
    """(controller, settings, plant, target generator, training steps) for ``spec``.

    ``spec`` is a controller file written by ``cortexsim robot train``, or a
    controller kind / preset (then the controller is untrained and steps is 0).
    The plant is built with ``plant_seed``; the caller closes the plant and the
    generator.
    """
    from . import build_controller, make_plant, make_targets
    from .settings import KINDS, load_settings, preset_path

    path = Path(spec)
    from_preset = spec in KINDS or path.suffix == ".toml" or (not path.exists() and path.suffix != ".npz")
    if from_preset:
        settings, seed, steps = load_settings(preset_path(spec) if spec in KINDS else spec), 0, 0
    else:
        _, meta = read_controller_file(path)
        settings, seed, steps = meta["settings"], int(meta["seed"]), int(meta["steps"])
    plant = make_plant(settings, plant_seed)
    generator = make_targets(settings)
    try:
        if from_preset:
            controller = build_controller(settings, seed, plant, generator)
        else:
            controller, _ = load_controller(path, plant=plant)
    except BaseException:
        plant.close()
        generator.close()
        raise
    return controller, settings, plant, generator, steps
