"""Evaluate the TRN, Kohonen and DLS controllers and a random policy through the Gymnasium env.

    python examples/evaluate_policies.py                     # trains tiny TRN and Kohonen maps first
    python examples/evaluate_policies.py --trn runs/robot_trn_s0/controller.npz --targets 20

Every policy reaches the same targets in ``cortexsim/SoftArmReach-v0``, made from the TRN's
preset (given, or a tiny one: the 3-DoF arm, targets within +-1.5 bar), with the evaluation's
protocol (:func:`cortexsim.robot.policies.evaluate_policy`: the arm reset once with the seed,
then carried from target to target).  The controllers act through their own reach loops
(``act``); the DLS baseline reads its ground truth (target position, joint positions) from
the environment's ``info``.  An episode ends when the gripper is within ``--success-px`` of
the target (the task's 1 px by default; the TRN's own loop corrects down to its
``tolerance_px``, so ``--success-px 0.3`` reproduces ``cortexsim robot evaluate`` for it),
after ``--max-steps`` movements, or when a controller's loop ends.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

import gymnasium

import cortexsim.robot  # noqa: F401  (registers cortexsim/SoftArmReach-v0)
from cortexsim.config import validate
from cortexsim.robot.controllers import load_settings
from cortexsim.robot.controllers.dls import DLSController
from cortexsim.robot.controllers.settings import CONTROLLER_SCHEMAS
from cortexsim.robot.controllers.store import load_controller, read_controller_file
from cortexsim.robot.controllers.training import train
from cortexsim.robot.policies import RandomPolicy, evaluate_policy

TINY_WORLD = {"arm": {"preset": "softarm_3dof.toml"},
              "workspace": {"pressure_low": [-1.5] * 3, "pressure_high": [1.5] * 3, "settle_time": 1.5}}
TINY_CONTROLLERS = {
    "trn": {"kind": "trn", "n_units": 12, "n_steps": 30, "lam": [3.0, 0.5], "epsilon": [0.3, 0.05],
            "coop_range": [4.0, 0.5], "theta_epsilon": [0.7, 0.3], "jacobian_epsilon": [0.7, 0.3],
            "explore": [0.3, 0.1], "n_corrections": 4, "backtrack": True},
    "kohonen": {"kind": "kohonen", "shape": [5, 5], "n_steps": 60, "sigma": [2.0, 0.5],
                "epsilon": [0.5, 0.05], "n_corrections": 4},
    "dls": {"kind": "dls", "n_corrections": 4},
}


def with_controller(settings: dict[str, Any], section: dict[str, Any]) -> dict[str, Any]:
    """``settings`` (arm, workspace) with another, validated, controller section."""
    return {**settings, "controller": validate(section, CONTROLLER_SCHEMAS[section["kind"]], "controller")}


def trained(kind: str, settings: dict[str, Any], given: str | None, folder: Path, seed: int):
    """The controller in ``given``, or a tiny one of ``kind`` trained now on ``settings``' world."""
    if given is None:
        section = TINY_CONTROLLERS[kind]
        print(f"training a tiny {kind} controller ({section['n_steps']} trials) ...", flush=True)
        given = train(with_controller(settings, section), section["n_steps"], seed, folder / kind)
    return load_controller(given)[0]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trn", help="a TRN controller.npz (default: train a tiny one)")
    parser.add_argument("--kohonen", help="a Kohonen controller.npz on the same preset (default: train a tiny one)")
    parser.add_argument("--targets", type=int, default=3, help="targets per policy")
    parser.add_argument("--seed", type=int, default=1, help="seed of the targets, the arm's drift and training")
    parser.add_argument("--max-steps", type=int, default=10, help="movements per episode at most")
    parser.add_argument("--success-px", type=float, default=1.0, help="an episode succeeds this close (px)")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        settings = (read_controller_file(args.trn)[1]["settings"] if args.trn
                    else load_settings({**TINY_WORLD, "controller": TINY_CONTROLLERS["trn"]}))
        env = gymnasium.make("cortexsim/SoftArmReach-v0", preset=settings, max_steps=args.max_steps,
                             success_px=args.success_px)
        try:
            policies = {"TRN": trained("trn", settings, args.trn, Path(tmp), args.seed),
                        "Kohonen": trained("kohonen", settings, args.kohonen, Path(tmp), args.seed),
                        "DLS": DLSController(with_controller(settings, TINY_CONTROLLERS["dls"])),
                        "random": RandomPolicy(env.action_space, seed=args.seed)}
            targets = env.unwrapped.targets.sample(args.targets, seed=args.seed)
            print(f"\n{args.targets} targets (seed {args.seed}), success within {args.success_px:g} px, "
                  f"at most {args.max_steps} movements\n")
            print(f"{'policy':<8} {'mean px':>8} {'median px':>9} {'mean mm':>8} {'success':>8} "
                  f"{'moves':>6} {'seconds':>8}")
            for name, policy in policies.items():
                start = time.perf_counter()
                r = evaluate_policy(env, policy, targets, args.seed)
                print(f"{name:<8} {r['mean_px']:8.2f} {r['median_px']:9.2f} {r['mean_mm']:8.1f} "
                      f"{r['success_rate']:8.0%} {r['mean_moves']:6.1f} {time.perf_counter() - start:8.1f}")
        finally:
            env.close()


if __name__ == "__main__":
    main()
