"""Positioning error of a controller on a seeded set of targets across the workspace.

Pixel error: the mean over the two cameras of the image distance between the
detected gripper and the target (the quantity of Schulten & Zeller's Fig. 11).
Millimetres: the ground-truth distance between the gripper's marker centre
and the target point (evaluation only).  The arm starts each movement where
the previous one ended, so hysteresis acts as on the real system.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .plant import ArmPlant


def evaluate_controller(controller, plant: ArmPlant, targets, **reach_options: Any) -> dict[str, Any]:
    """Reach every target in turn; summary statistics plus the per-target errors."""
    px, mm, corrections = [], [], []
    for target_px, target_pos in zip(targets.pixels, targets.positions):
        reach = controller.reach(plant, target_px, target_pos, **reach_options)
        px.append(reach.final_error_px)
        mm.append(float(np.linalg.norm(plant.true_position() - target_pos) * 1000.0))
        corrections.append(reach.n_corrections)
    return summarize(np.array(px), np.array(mm), np.array(corrections), targets.workspace_size_mm())


def summarize(px: np.ndarray, mm: np.ndarray, corrections: np.ndarray, workspace_mm: float) -> dict[str, Any]:
    """Mean, median and 90th percentile of the pixel (seen targets) and millimetre errors, and the lists."""
    seen = px[np.isfinite(px)]
    stat = (lambda f, a: float(f(a)) if a.size else float("nan"))
    return {
        "n_targets": int(px.size), "n_unseen": int(px.size - seen.size),
        "mean_px": stat(np.mean, seen), "median_px": stat(np.median, seen),
        "p90_px": stat(lambda a: np.percentile(a, 90), seen),
        "mean_mm": stat(np.mean, mm), "median_mm": stat(np.median, mm),
        "p90_mm": stat(lambda a: np.percentile(a, 90), mm),
        "mean_corrections": stat(np.mean, corrections),
        "workspace_mm": float(workspace_mm),
        # one target spans no workspace: no percentage of it
        "mean_percent_of_workspace": float(100.0 * np.mean(mm) / workspace_mm) if workspace_mm > 0 else float("nan"),
        "errors_px": px.tolist(), "errors_mm": mm.tolist(),
    }
