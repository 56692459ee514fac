"""Long drift: does continued learning keep the TRN controller's error down?

After training, the muscles keep drifting; a map that keeps learning from its own
goal-directed movements should keep up, a frozen map should not
(docs/robot_learning.md, "Long drift").  Protocol, per seed ``s``:

* the map: the preset ``robot_trn`` trained for :data:`TRAIN_STEPS` steps with
  seed ``s`` (:func:`trained_map`; ``cortexsim robot train trn --steps 600 --seed s``);
* a fresh arm (drift seed ``30000 + s``) under a drift condition (:data:`CONDITIONS`),
  and one fixed sequence of targets, the same for every mode and condition
  (:func:`target_sequence`);
* every movement: the coarse move and the corrections of Schulten & Zeller's eq. [3]
  (:data:`DRIFT_CORRECTIONS`, few, so that the map's own accuracy shows, or the
  preset's own setting, ``"preset"``: up to 10 with the adaptive gain and backtracking);
* modes (:data:`MODES`): the map frozen, or learning during use by the Widrow-Hoff
  rules of eq. [2] at the schedules' final rates (or rates floored at 0.3), with or
  without the shared slow output offset, with or without learning the Jacobians.

:func:`run_mode` runs one arm, map and mode; :func:`run_experiment` runs a grid of
them into a :class:`~cortexsim.robot.experiments.drift_store.DriftStore`;
:func:`summary` and :func:`table` are the numbers the figure and the docs quote.
"""

from __future__ import annotations

import copy
import time
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from .drift_store import DEFAULT_CORRECTIONS, DriftStore, RunKey

PRESET = "robot_trn"
TRAIN_STEPS = 600
DRIFT_CORRECTIONS = int(DEFAULT_CORRECTIONS)
BLOCK = 20              # movements per block of the summaries' "last block" and of the figure's points
LAST = 40               # movements of the "last" summaries of the full-controller runs
# The ageing runs by simulated time, and a movement with more corrections takes longer: the
# full-controller runs are also summarised over the simulated minutes of the second half of
# the 240-movement, 3-correction runs (17.5-35 min), i.e. at the same drift.
WINDOW_MIN = (17.5, 35.0)
# The preset's wander (std 0.03, 1800 s) made 2x stronger and 6x faster, so that a few
# hundred movements span several correlation times.
DRIFT_STD, DRIFT_TIME = 0.06, 300.0
# Ageing (robot/drift.py), accelerated like the wander: mean relative gain lost per simulated hour.
AGING_RATE, AGING_SPREAD = 0.5, 0.5
WEAR_RATE = 0.2
SLOW_AGING_RATE = 0.1

CONDITIONS: dict[str, dict[str, Any]] = {
    "none": {"enabled": False},   # reference: the same maps and targets without any drift
    # the preset's Ornstein-Uhlenbeck wander, 2x stronger and 6x faster: bounded, mean-reverting
    "ou": {"stationary_std": DRIFT_STD, "time_constant": DRIFT_TIME},
    # the same plus a monotone ageing of the muscles, spread between muscles
    "aging": {"stationary_std": DRIFT_STD, "time_constant": DRIFT_TIME,
              "aging_rate": AGING_RATE, "aging_spread": AGING_SPREAD},
    # A gentler ageing: over a 240-movement run (~70 min) the muscles keep 72-85 % of their
    # force on average (measured), so the arm still reaches its workspace.
    "wear": {"stationary_std": DRIFT_STD, "time_constant": DRIFT_TIME,
             "aging_rate": WEAR_RATE, "aging_spread": AGING_SPREAD},
    # The preset's own (calibrated, not accelerated) wander, std 0.03 over 1800 s, and a slow
    # ageing: within one movement the gains hardly change, over a 480-movement run (~80
    # simulated minutes) the wander decorrelates ~2.6 times and the muscles lose ~13 %.
    "slow": {"stationary_std": 0.03, "time_constant": 1800.0,
             "aging_rate": SLOW_AGING_RATE, "aging_spread": AGING_SPREAD},
}
MODES: dict[str, dict[str, float]] = {
    "frozen": {},
    "learning (final rates)": {"continued_rate_floor": 0.0, "continued_jacobians": True},
    "learning (rates >= 0.3)": {"continued_rate_floor": 0.3, "continued_jacobians": True},
    "learning (final rates) + shared offset": {"continued_rate_floor": 0.0, "shared_correction": 0.2,
                                               "continued_jacobians": True},
    # Gain drift moves the equilibria (theta) much more than the local slopes (A), while
    # single displacements during use are biased by creep and hysteresis: learn theta only.
    "learning theta only + shared offset": {"continued_rate_floor": 0.0, "shared_correction": 0.2,
                                            "continued_jacobians": False},
}

_MODES4 = ("frozen", "learning (final rates)", "learning (rates >= 0.3)", "learning (final rates) + shared offset")
_OFFSET = ("frozen", "learning (final rates) + shared offset")
_THETA = ("frozen", "learning theta only + shared offset")
#: every run behind the published figures and tables: (key, modes, seeds)
PROTOCOL: list[tuple[RunKey, tuple[str, ...], tuple[int, ...]]] = [
    (RunKey("ou"), _MODES4, (0, 1, 2)),
    (RunKey("aging"), _MODES4, (0, 1, 2)),
    (RunKey("aging", 240), ("frozen", "learning (final rates)", "learning (final rates) + shared offset"), (0, 1, 2)),
    (RunKey("none", 240), ("frozen",), (0, 1, 2)),
    (RunKey("aging", 240, "preset"), _OFFSET, (0, 1, 2)),
    (RunKey("none", 240, "preset"), ("frozen",), (0, 1, 2, 3, 4)),
    (RunKey("ou", 240, "preset"), _OFFSET, (0, 1, 2)),
    (RunKey("ou", 240, "preset", "reachable"), _OFFSET, (0, 1, 2)),
    (RunKey("wear", 240, "preset", "reachable"), (*_OFFSET, _THETA[1]), (0, 1, 2)),
    (RunKey("slow", 480, "preset", "reachable"), _THETA, (0, 1, 2, 3, 4)),
    (RunKey("slow", 480, "preset", "reachable"), (_OFFSET[1],), (0, 1, 2)),
    (RunKey("slow", 480, "preset"), _THETA, (0, 1, 2)),
]
#: the README's headline: the preset's wander + slow ageing, 80 simulated minutes, reachable targets
HEADLINE = RunKey("slow", 480, "preset", "reachable")
#: its no-drift reference (the same maps and targets, frozen, the full controller)
REFERENCE = RunKey("none", 240, "preset")


def config() -> dict[str, Any]:
    """The experiment's settings, as recorded with the figure."""
    return {"preset": PRESET, "train_steps": TRAIN_STEPS, "drift_corrections": DRIFT_CORRECTIONS,
            "block": BLOCK, "last": LAST, "window_min": list(WINDOW_MIN),
            "conditions": CONDITIONS, "modes": MODES, "arm_seed": "30000 + seed",
            "targets": "default_rng([seed, 40])"}


def describe(cname: str) -> str:
    """A drift condition in words (figure titles)."""
    c = CONDITIONS[cname]
    if not c.get("enabled", True):
        return "no drift"
    what = f"OU wander std {c['stationary_std']}, {c['time_constant']:.0f} s"
    if c.get("aging_rate", 0) > 0:
        what += f" + ageing {c['aging_rate']:.2f}/h (spread {c['aging_spread']})"
    return what


def corrections_label(corrections: str) -> str:
    return ("the preset's corrections (up to 10, adaptive gain, backtracking)" if corrections == "preset"
            else f"{corrections} corrections")


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def trained_map(seed: int, maps: Path, steps: int = TRAIN_STEPS) -> Path:
    """The ``steps``-step map of this seed, ``maps/map_s<seed>/controller.npz`` (trained now if missing)."""
    from ..controllers import load_settings
    from ..controllers.training import train

    path = Path(maps) / f"map_s{seed}" / "controller.npz"
    if not path.is_file():
        log(f"training seed {seed} ({steps} steps) into {path.parent}")
        train(load_settings(PRESET), steps, seed, path.parent, checkpoint_every=100)
    return path


def target_sequence(settings: dict[str, Any], seed: int, n: int) -> np.ndarray:
    """The fixed sequence of target pixels of this seed (shared by all modes and conditions)."""
    from ..controllers import make_targets

    gen = make_targets(settings)
    try:
        rng = np.random.default_rng([seed, 40])
        return np.array([gen.draw(rng)[0] for _ in range(n)])
    finally:
        gen.close()


def run_mode(map_path: Path, condition: dict[str, float], mode: dict[str, float], seed: int,
             targets: np.ndarray, corrections: str = DEFAULT_CORRECTIONS,
             reachable: bool = False) -> dict[str, Any]:
    """One arm under drift, one map (frozen or learning), the target sequence in turn.

    ``reachable``: instead of ``targets`` (drawn on the fresh arm), each target is drawn
    when it is shown, from the same random stream, on a nominal arm with the drifting
    arm's current muscle gains (:meth:`cortexsim.robot.targets.TargetGenerator.draw`): a
    point the arm can reach now.  The drift moves the reachable volume (a held joint's
    pair drifting apart tilts the whole arm), so a fresh arm's target may lie out of
    reach; without drift both ways give the same targets.

    ``corrections``: the number of corrections of eq. [3] per movement, or ``preset``
    (the map's own ``n_corrections``).  Recorded per movement: ``n_corr``, the
    corrective steps of eq. [3] actually made (fewer than allowed when the error fell
    below ``tolerance_px``), ``returned`` (1 where the backtracking went back to the
    best command seen: one more movement of the arm), ``to_1px`` (the corrective steps
    after which the error was first <= 1 px; -1: never) and ``errors_px`` (the error
    after each movement of the reach, 0 = the coarse move).
    """
    from ..controllers import make_plant, make_targets
    from ..controllers.settings import EQ3_CORRECTIONS_ONLY
    from ..controllers.store import load_controller

    ctl, meta = load_controller(map_path)
    settings = copy.deepcopy(meta["settings"])
    # The long-drift runs are eq. [3]'s corrections (and ``returned`` counts one return at most):
    # a map trained since the preset turned probes and restarts on keeps them off here.
    settings["controller"].update(EQ3_CORRECTIONS_ONLY)
    settings["controller"].update(mode)
    ctl.settings = settings
    drifty = copy.deepcopy(settings)
    drifty["arm_preset"]["drift"]["enabled"] = True
    drifty["arm_preset"]["drift"].update(condition)
    plant = make_plant(drifty, 30_000 + seed)
    learn = bool(mode)
    c = settings["controller"]
    n_corr = int(c["n_corrections"]) if corrections == "preset" else int(corrections)
    out: dict[str, Any] = {
        "corrections": {"setting": corrections, "n_corrections": n_corr,
                        "tolerance_px": c["tolerance_px"], "backtrack": bool(c.get("backtrack", False))},
        "targets": "reachable" if reachable else "nominal",
        "coarse_px": [], "final_px": [], "n_corr": [], "returned": [], "to_1px": [], "errors_px": [],
        "time_s": [], "gains": [], "bias": [], "target_px": []}
    gen = make_targets(settings) if reachable else None
    rng = np.random.default_rng([seed, 40])     # the stream of target_sequence
    try:
        for k in range(len(targets)):
            px = gen.draw(rng, plant.arm.drift.gains)[0] if reachable else targets[k]
            out["target_px"].append(np.round(px, 3).tolist())
            reach = ctl.reach(plant, px, n_corrections=n_corr, learn=learn)
            # The backtracking return is one movement more than the corrections allowed: a reach
            # that stopped early (tolerance reached, gripper lost) never returns.
            returned = reach.n_corrections > n_corr
            out["coarse_px"].append(float(reach.errors_px[0]))
            out["final_px"].append(float(reach.final_error_px))
            out["n_corr"].append(reach.n_corrections - int(returned))
            out["returned"].append(int(returned))
            e = np.array(reach.errors_px, float)
            hit = np.flatnonzero(np.where(np.isfinite(e), e, np.inf) <= 1.0)
            out["to_1px"].append(int(hit[0]) if hit.size else -1)
            out["errors_px"].append([round(float(v), 3) if np.isfinite(v) else None for v in e])
            out["time_s"].append(plant.arm.time)
            out["gains"].append(plant.arm.drift.gains.round(5).tolist())
            out["bias"].append(ctl.bias.round(5).tolist())
    finally:
        plant.close()
        if gen is not None:
            gen.close()
    return out


def summary(run: dict[str, list], block: int = BLOCK) -> dict[str, float]:
    """Mean errors over the first and second half and the last block of a run.

    Runs that record ``n_corr`` also get the last ``LAST`` movements' mean, the
    fractions of movements ending <= 1 px (a lost gripper counts as a miss), the
    mean number of corrective steps used, and the same over the simulated-time
    window :data:`WINDOW_MIN`.
    """
    c, f = np.array(run["coarse_px"], float), np.array(run["final_px"], float)
    h = len(c) // 2
    m = (lambda a: float(np.nanmean(a)) if np.isfinite(a).any() else float("nan"))
    out = {"coarse_first_half": m(c[:h]), "final_first_half": m(f[:h]),
           "coarse_second_half": m(c[h:]), "final_second_half": m(f[h:]),
           "final_second_half_median": float(np.nanmedian(f[h:])),
           "coarse_last_block": m(c[-block:]), "final_last_block": m(f[-block:]),
           "lost": int(np.sum(~np.isfinite(f)))}
    if "n_corr" in run:
        k = np.array(run["n_corr"], float)
        ok = np.where(np.isfinite(f), f, np.inf) <= 1.0
        out.update({"final_last": m(f[-LAST:]), "coarse_last": m(c[-LAST:]),
                    "le_1px_first_half": float(ok[:h].mean()), "le_1px_second_half": float(ok[h:].mean()),
                    "le_1px_last": float(ok[-LAST:].mean()),
                    "corrections_first_half": float(k[:h].mean()), "corrections_second_half": float(k[h:].mean()),
                    "corrections_last": float(k[-LAST:].mean()),
                    "returned_second_half": float(np.mean(run["returned"][h:]))})
        t_min = np.array(run["time_s"], float) / 60
        w = (t_min > WINDOW_MIN[0]) & (t_min <= WINDOW_MIN[1])
        if w.any():
            out.update({"window_moves": int(w.sum()),
                        "final_window": m(f[w]), "coarse_window": m(c[w]), "le_1px_window": float(ok[w].mean()),
                        "corrections_window": float(k[w].mean())})
        if "to_1px" in run:
            # Corrective steps to first reach <= 1 px, over the movements that did.
            t = np.array(run["to_1px"], float)
            t[t < 0] = np.nan
            out.update({"to_1px_second_half": m(t[h:]), "to_1px_last": m(t[-LAST:]),
                        "reached_1px_second_half": float(np.isfinite(t[h:]).mean())})
    return out


def winner_statistics(map_path: Path, targets: np.ndarray, coop_range: float,
                      block: int = BLOCK) -> dict[str, float]:
    """How often continued learning can update the unit a movement uses, before it is used.

    With the trained (frozen) prototypes: the number of distinct winners over the
    targets, and for each movement the summed cooperation weight ``h`` that the
    earlier movements gave to its winner (``coop_range`` ranks) -- the effective
    number of updates that unit received from the drift run so far.
    """
    from ..controllers.store import load_controller

    ctl, _ = load_controller(map_path)
    m = ctl.map
    winners = np.array([int(m.nearest(u)[0]) for u in targets])
    h = np.array([m.neighbourhood(u, coop_range) for u in targets])          # (n, N)
    prior = np.array([h[:i, winners[i]].sum() for i in range(len(targets))])
    half = len(targets) // 2
    return {"distinct_winners": int(len(set(winners.tolist()))), "n_units": int(m.n_units),
            "mean_prior_updates_second_half": float(prior[half:].mean()),
            "mean_prior_updates_last_block": float(prior[-block:].mean()),
            "coop_range": float(coop_range)}


def run_experiment(store: DriftStore, keys: Iterable[RunKey], modes: Iterable[str], seeds: Iterable[int],
                   maps: Path, *, train_steps: int = TRAIN_STEPS, missing_only: bool = False,
                   block: int = BLOCK) -> None:
    """Every key x mode x seed into ``store`` (each run stored as soon as it ends).

    ``maps``: the folder of the trained maps (:func:`trained_map`); ``missing_only``:
    skip what the store already holds (so an interrupted grid can be resumed).
    """
    from ..controllers import load_settings

    settings = load_settings(PRESET)
    keys, modes = list(keys), list(modes)
    for seed in seeds:
        todo = [(k, m) for k in keys for m in modes if not (missing_only and store.has(k, m, seed))]
        if not todo:
            continue
        map_path = trained_map(seed, maps, train_steps)
        for moves in sorted({k.moves for k, _ in todo}):
            targets = target_sequence(settings, seed, moves)
            winners = winner_statistics(map_path, targets, settings["controller"]["continued_coop_range"], block)
            for key, mname in (t for t in todo if t[0].moves == moves):
                t0 = time.time()
                run = run_mode(map_path, CONDITIONS[key.condition], MODES[mname], seed, targets,
                               key.corrections, reachable=key.targets == "reachable")
                if mname != "frozen":
                    run.pop("gains")     # the drift is a function of time: kept with the frozen runs
                store.put(key, mname, seed, run, winners)
                s = summary(run, block)
                log(f"seed {seed} {key.label()}, {mname}: coarse {s['coarse_first_half']:.2f} -> "
                    f"{s['coarse_second_half']:.2f} px, after {corrections_label(key.corrections)} "
                    f"{s['final_first_half']:.2f} -> {s['final_second_half']:.2f} px, "
                    f"{s['le_1px_second_half']:.0%} <= 1 px, {s['corrections_second_half']:.2f} corrections "
                    f"(2nd half) ({time.time() - t0:.0f} s)")


def run_protocol(store: DriftStore, maps: Path) -> None:
    """The runs of :data:`PROTOCOL` that ``store`` lacks (hours from an empty store)."""
    for key, modes, seeds in PROTOCOL:
        run_experiment(store, [key], modes, seeds, maps, missing_only=True)


def table(store: DriftStore, block: int = BLOCK) -> list[dict[str, Any]]:
    """Per key and mode: the summaries per seed, their mean over seeds, and (learning modes)
    the second-half differences to the frozen map on the same arm and targets, per seed."""
    out = []
    for key in store.keys():
        runs = store.runs(key)
        frozen = {s: summary(r, block) for s, r in runs.get("frozen", {}).items()}
        for mname, seeds in runs.items():
            per_seed = frozen if mname == "frozen" else {s: summary(r, block) for s, r in seeds.items()}
            names = next(iter(per_seed.values())).keys()
            entry: dict[str, Any] = {
                "condition": key.condition, "moves": key.moves, "corrections": key.corrections,
                "targets": key.targets, "mode": mname, "seeds": sorted(per_seed),
                "mean": {k: float(np.nanmean([v[k] for v in per_seed.values()])) for k in names},
                "per_seed": {str(s): v for s, v in per_seed.items()}}
            if mname != "frozen" and frozen:
                first = per_seed[next(iter(per_seed))]
                entry["minus_frozen_second_half"] = {
                    k: {str(s): per_seed[s][k] - frozen[s][k] for s in per_seed if s in frozen}
                    for k in ("coarse_second_half", "final_second_half", "corrections_second_half",
                              "le_1px_second_half") if k in first}
            out.append(entry)
    return out


def find(rows: list[dict[str, Any]], key: RunKey, mode: str) -> dict[str, Any] | None:
    """The row of :func:`table` for ``key`` and ``mode`` (None if absent)."""
    for r in rows:
        if RunKey.from_record(r) == key and r["mode"] == mode:
            return r
    return None
