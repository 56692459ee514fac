"""Fig. 11 (long drift): does continued learning keep the TRN controller's error down?

The issue's goal (docs/robot_learning.md): after training, the muscles keep
drifting; a map that keeps learning from its own goal-directed movements should
keep up, a frozen map should not.  Protocol, per seed ``s``:

* the map: ``cortexsim robot train trn --steps 600 --seed s`` (the preset
  ``scenes/robot_trn.toml``; trained here if ``--maps DIR/map_s<s>/controller.npz`` is missing);
* a fresh arm (drift seed ``30000 + s``) under a strong drift, and one fixed
  sequence of ``--moves`` targets (the same for every mode and condition);
* every movement: coarse move + ``DRIFT_CORRECTIONS`` corrections of eq. [3]
  (the preset's adaptive gain); errors in px after the coarse move and at the end;
* modes (:data:`MODES`): the map frozen; continued learning at the schedules'
  final rates (eps_theta 0.3, eps_A 0.1; cooperation 3 ranks); continued
  learning with both rates floored at 0.3 (the earlier choice); final rates +
  the shared output offset (eta 0.2); the same but theta only (the Jacobians
  are left as trained: ``continued_jacobians = false``);
* drift conditions (:data:`CONDITIONS`): ``none`` -- the reference, no drift
  (frozen map only, dashed); ``ou`` -- the preset's Ornstein-Uhlenbeck
  gain wander made 2x stronger and 6x faster (std 0.06, 300 s: bounded,
  mean-reverting); ``aging`` -- the same plus the muscles' slow monotone ageing
  (``robot/drift.py``, accelerated: ``AGING_RATE`` of the gain per simulated hour,
  spread 0.5 between muscles); ``wear`` -- the wander plus a gentler ageing
  (``WEAR_RATE``); ``slow`` -- the preset's own wander (std 0.03, 1800 s: within
  one movement the gains hardly change) plus ``SLOW_AGING_RATE``, for runs of
  ~480 movements (~80 simulated minutes).

``--targets reachable`` draws each target when it is shown, with the drifting arm's
current muscle gains (a point it can reach now; without drift the same targets), and
stores the runs under ``<key>/t=reachable``, drawn in ``fig11_long_drift_reachable.png``;
``nominal`` (the default) draws them on the fresh arm, so that a drift that tilts the arm
puts some out of reach.  Several processes may run conditions or modes at once: each
merges the JSON on disk before writing (under a lock).

Output: ``figures/output/fig11_long_drift.png`` (errors against movements, mean of
blocks of ``BLOCK`` movements over seeds, band = min..max over seeds) and ``.json``
(config, seeds, per-movement errors and times, summaries).  Each run merges into
the JSON, so conditions and seeds may be run separately:

    python figures/fig11_long_drift.py --condition ou --seeds 0 1 2
    python figures/fig11_long_drift.py --condition aging --seeds 0 1 2
    python figures/fig11_long_drift.py --replot

``--corrections N|preset`` (default ``DRIFT_CORRECTIONS``) sets the corrections per
movement; ``preset`` is the map's own setting (up to 10, adaptive gain, backtracking: the
full Fig. 11 controller).  Its runs are stored under ``<key>/c=<N|preset>`` (the default's
keys are unchanged), record per movement the corrective steps used (``n_corr``), the
backtracking return, the steps to first reach <= 1 px and the error trajectory, and are
drawn in ``figures/output/fig11_long_drift_full.png`` (error, fraction <= 1 px, corrections
used; the no-drift reference dashed):

    python figures/fig11_long_drift.py --condition aging --moves 240 --corrections preset \
        --seeds 0 1 2 --modes frozen "learning (final rates) + shared offset"
    python figures/fig11_long_drift.py --condition none --moves 240 --corrections preset \
        --seeds 0 1 2 --modes frozen
    python figures/fig11_long_drift.py --condition slow --moves 480 --corrections preset \
        --targets reachable --seeds 0 1 2 --modes frozen "learning theta only + shared offset"
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from cortexsim.io import atomic_savefig

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cortexsim.errors import ConfigError  # noqa: E402
from cortexsim.io import _jsonable, atomic_write_text, versions  # noqa: E402
from robot.controllers import load_settings, make_plant, make_targets  # noqa: E402

OUT = ROOT / "figures" / "output"
PRESET = ROOT / "scenes" / "robot_trn.toml"
MAPS = ROOT / "runs" / "fig11_long_drift"
TRAIN_STEPS = 600
DRIFT_CORRECTIONS = 3   # few corrections, so that the map's own accuracy shows
BLOCK = 20              # movements per point of the figure
DEFAULT_MOVES = 120     # runs of another length are stored as "<condition>@<moves>"
LAST = 40               # movements of the "last" summaries of the full-controller runs
# The ageing runs by simulated time, and a movement with more corrections takes longer: the
# full-controller runs are also summarised over the simulated minutes of the second half of
# the 240-movement, 3-correction runs (17.5-35 min), i.e. at the same drift.
WINDOW_MIN = (17.5, 35.0)
# The preset's wander (std 0.03, 1800 s) made 2x stronger and 6x faster (as Fig. 11 panel c).
DRIFT_STD, DRIFT_TIME = 0.06, 300.0
# Ageing, accelerated like the wander: mean relative gain lost per simulated hour.
AGING_RATE, AGING_SPREAD = 0.5, 0.5
WEAR_RATE = 0.2
SLOW_AGING_RATE = 0.1

CONDITIONS: dict[str, dict[str, Any]] = {
    "none": {"enabled": False},   # reference: the same maps and targets without any drift
    "ou": {"stationary_std": DRIFT_STD, "time_constant": DRIFT_TIME},
    "aging": {"stationary_std": DRIFT_STD, "time_constant": DRIFT_TIME,
              "aging_rate": AGING_RATE, "aging_spread": AGING_SPREAD},
    # A gentler ageing (WEAR_RATE per simulated hour): over a 240-movement run (~70 min) the
    # muscles keep 72-85 % of their force on average (measured), so the arm still reaches
    # its workspace.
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
COLORS = {"frozen": "tab:gray", "learning (final rates)": "tab:blue",
          "learning (rates >= 0.3)": "tab:orange", "learning (final rates) + shared offset": "tab:purple",
          "learning theta only + shared offset": "tab:green"}


def run_key(cname: str, moves: int, corrections: str, targets: str = "nominal") -> str:
    """The JSON key of a run: ``<condition>[@<moves>][/c=<corrections>][/t=reachable]``.

    The defaults (``DEFAULT_MOVES`` movements, ``DRIFT_CORRECTIONS`` corrections, nominal
    targets) are left out, so the keys of the earlier runs stay valid.
    """
    key = cname if moves == DEFAULT_MOVES else f"{cname}@{moves}"
    key = key if corrections == str(DRIFT_CORRECTIONS) else f"{key}/c={corrections}"
    return key if targets == "nominal" else f"{key}/t={targets}"


def parse_key(key: str) -> tuple[str, int, str]:
    """(condition, movements, corrections setting) of a JSON key (see :func:`run_key`)."""
    key, _, _ = key.partition("/t=")
    base, _, corr = key.partition("/c=")
    cname, _, moves = base.partition("@")
    return cname, int(moves) if moves else DEFAULT_MOVES, corr or str(DRIFT_CORRECTIONS)


def targets_of_key(key: str) -> str:
    """``nominal`` or ``reachable``: how the run's targets were drawn (see :func:`run_mode`)."""
    return key.partition("/t=")[2] or "nominal"


def corrections_arg(value: str) -> str:
    """``--corrections``: a number of corrections, or ``preset`` (the map's own setting)."""
    if value == "preset":
        return value
    try:
        n = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer or 'preset', got {value!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError("--corrections must be >= 0")
    return str(n)


def corrections_label(corrections: str) -> str:
    return ("the preset's corrections (up to 10, adaptive gain, backtracking)" if corrections == "preset"
            else f"{corrections} corrections")


def describe(cname: str) -> str:
    """A drift condition in words (figure titles)."""
    c = CONDITIONS[cname]
    if not c.get("enabled", True):
        return "no drift"
    what = f"OU wander std {c['stationary_std']}, {c['time_constant']:.0f} s"
    if c.get("aging_rate", 0) > 0:
        what += f" + ageing {c['aging_rate']:.2f}/h (spread {c['aging_spread']})"
    return what


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def trained_map(seed: int, maps: Path) -> Path:
    """The 600-step map of this seed (trained now if its file is missing)."""
    path = maps / f"map_s{seed}" / "controller.npz"
    if not path.is_file():
        from robot.controllers.training import train
        log(f"training seed {seed} ({TRAIN_STEPS} steps) into {path.parent}")
        settings = load_settings(PRESET)
        train(settings, TRAIN_STEPS, seed, path.parent, checkpoint_every=100)
    return path


def target_sequence(settings: dict[str, Any], seed: int, n: int) -> np.ndarray:
    """The fixed sequence of target pixels of this seed (shared by all modes and conditions)."""
    gen = make_targets(settings)
    try:
        rng = np.random.default_rng([seed, 40])
        return np.array([gen.draw(rng)[0] for _ in range(n)])
    finally:
        gen.close()


def run_mode(map_path: Path, condition: dict[str, float], mode: dict[str, float], seed: int,
             targets: np.ndarray, corrections: str = str(DRIFT_CORRECTIONS),
             reachable: bool = False) -> dict[str, Any]:
    """One arm under drift, one map (frozen or learning), the target sequence in turn.

    ``reachable``: instead of ``targets`` (drawn on the fresh arm), each target is drawn
    when it is shown, from the same random stream, on a nominal arm with the drifting
    arm's current muscle gains (:meth:`robot.targets.TargetGenerator.draw`): a point the
    arm can reach now.  The drift moves the reachable volume (a held joint's pair drifting
    apart tilts the whole arm), so a fresh arm's target may lie out of reach; without
    drift both ways give the same targets.

    ``corrections``: the number of corrections of eq. [3] per movement, or ``preset``
    (the map's own ``n_corrections``).  Recorded per movement: ``n_corr``, the
    corrective steps of eq. [3] actually made (fewer than allowed when the error fell
    below ``tolerance_px``), ``returned`` (1 where the backtracking went back to the
    best command seen: one more movement of the arm), ``to_1px`` (the corrective steps
    after which the error was first <= 1 px; -1: never) and ``errors_px`` (the error
    after each movement of the reach, 0 = the coarse move).
    """
    from robot.controllers.store import load_controller

    ctl, meta = load_controller(map_path)
    settings = copy.deepcopy(meta["settings"])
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


def summary(run: dict[str, list]) -> dict[str, float]:
    """Mean errors over the first and second half and the last block of a run.

    Runs that record ``n_corr`` also get the last ``LAST`` movements' mean, the
    fractions of movements ending <= 1 px (a lost gripper counts as a miss) and the
    mean number of corrective steps used.
    """
    c, f = np.array(run["coarse_px"], float), np.array(run["final_px"], float)
    h = len(c) // 2
    m = (lambda a: float(np.nanmean(a)) if np.isfinite(a).any() else float("nan"))
    out = {"coarse_first_half": m(c[:h]), "final_first_half": m(f[:h]),
           "coarse_second_half": m(c[h:]), "final_second_half": m(f[h:]),
           "final_second_half_median": float(np.nanmedian(f[h:])),
           "coarse_last_block": m(c[-BLOCK:]), "final_last_block": m(f[-BLOCK:]),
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


def winner_statistics(map_path: Path, targets: np.ndarray, coop_range: float) -> dict[str, float]:
    """How often continued learning can update the unit a movement uses, before it is used.

    With the trained (frozen) prototypes: the number of distinct winners over the
    targets, and for each movement the summed cooperation weight ``h`` that the
    earlier movements gave to its winner (``coop_range`` ranks) -- the effective
    number of updates that unit received from the drift run so far.
    """
    from robot.controllers.store import load_controller

    ctl, _ = load_controller(map_path)
    m = ctl.map
    winners = np.array([int(m.nearest(u)[0]) for u in targets])
    h = np.array([m.neighbourhood(u, coop_range) for u in targets])          # (n, N)
    prior = np.array([h[:i, winners[i]].sum() for i in range(len(targets))])
    half = len(targets) // 2
    return {"distinct_winners": int(len(set(winners.tolist()))), "n_units": int(m.n_units),
            "mean_prior_updates_second_half": float(prior[half:].mean()),
            "mean_prior_updates_last_block": float(prior[-BLOCK:].mean()),
            "coop_range": float(coop_range)}


def simulate(args: argparse.Namespace, results: dict[str, Any]) -> None:
    settings = load_settings(PRESET)
    for seed in args.seeds:
        map_path = trained_map(seed, args.maps)
        targets = target_sequence(settings, seed, args.moves)
        results.setdefault("winners", {})[f"{seed}@{args.moves}"] = winner_statistics(
            map_path, targets, settings["controller"]["continued_coop_range"])
        for cname in args.condition:
            key = run_key(cname, args.moves, args.corrections, args.targets)
            for mname in args.modes:
                t0 = time.time()
                run = run_mode(map_path, CONDITIONS[cname], MODES[mname], seed, targets, args.corrections,
                               reachable=args.targets == "reachable")
                run["summary"] = summary(run)
                results.setdefault("runs", {}).setdefault(key, {}).setdefault(mname, {})[str(seed)] = run
                s = run["summary"]
                log(f"seed {seed} {key:5s} {mname:40s}: coarse {s['coarse_first_half']:.2f} -> "
                    f"{s['coarse_second_half']:.2f} px, after {corrections_label(args.corrections)} "
                    f"{s['final_first_half']:.2f} -> {s['final_second_half']:.2f} px, "
                    f"{s['le_1px_second_half']:.0%} <= 1 px, {s['corrections_second_half']:.2f} corrections "
                    f"(2nd half) ({time.time() - t0:.0f} s)")
                write(results, merge=not args.fresh)


def merge_from_disk(results: dict[str, Any]) -> None:
    """Add the runs another process wrote meanwhile (this process's own runs win).

    Several processes may simulate different conditions or seeds into the one JSON; each
    merges what is on disk before it writes (under a lock), so none loses another's runs.
    """
    path = OUT / "fig11_long_drift.json"
    if not path.is_file():
        return
    disk = json.loads(path.read_text())
    for key, modes in disk.get("runs", {}).items():
        for mname, seeds in modes.items():
            mine = results.setdefault("runs", {}).setdefault(key, {}).setdefault(mname, {})
            for seed, run in seeds.items():
                mine.setdefault(seed, run)
    for k, v in disk.get("winners", {}).items():
        results.setdefault("winners", {}).setdefault(k, v)


def write(results: dict[str, Any], merge: bool = True) -> None:
    """Write the JSON atomically; ``merge``: first add the runs other processes wrote."""
    import fcntl

    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / ".fig11_long_drift.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if merge:
            merge_from_disk(results)
        _write(results)


def _write(results: dict[str, Any]) -> None:
    results["config"] = {"preset": str(PRESET.relative_to(ROOT)), "train_steps": TRAIN_STEPS,
                         "drift_corrections": DRIFT_CORRECTIONS, "block": BLOCK, "last": LAST,
                         "window_min": list(WINDOW_MIN),
                         "conditions": CONDITIONS, "modes": MODES, "arm_seed": "30000 + seed",
                         "targets": "default_rng([seed, 40])",
                         "keys": "<condition>[@<moves>][/c=<corrections>]; moves 120 and corrections "
                                 f"{DRIFT_CORRECTIONS} left out; c=preset: the map's n_corrections, "
                                 "adaptive gain and backtracking"}
    results["versions"] = versions()
    runs = results.get("runs", {})
    for modes in runs.values():
        for mname, seeds in modes.items():
            for run in seeds.values():
                if mname != "frozen":
                    run.pop("gains", None)     # the drift is a function of time: kept with the frozen runs
    results["table"] = table(runs)
    # Compact (no indent): the per-movement lists make the file large.
    atomic_write_text(OUT / "fig11_long_drift.json",
                      json.dumps(results, separators=(",", ":"), default=_jsonable) + "\n")


def table(runs: dict[str, Any]) -> dict[str, Any]:
    """Per condition and mode: the summaries per seed and their mean over seeds."""
    out: dict[str, Any] = {}
    for cname, modes in runs.items():
        for mname, seeds in modes.items():
            per_seed = {s: r["summary"] for s, r in seeds.items()}
            keys = next(iter(per_seed.values())).keys()
            mean = {k: float(np.nanmean([v[k] for v in per_seed.values()])) for k in keys}
            entry = {"per_seed": per_seed, "mean": mean, "seeds": sorted(per_seed)}
            frozen = modes.get("frozen", {})
            if mname != "frozen" and frozen:
                # Paired with the frozen map (same arm seed, same targets): second-half mean
                # error of this mode minus the frozen map's, per seed.
                entry["minus_frozen_second_half"] = {
                    k: {s: per_seed[s][k] - frozen[s]["summary"][k] for s in per_seed if s in frozen}
                    for k in ("coarse_second_half", "final_second_half", "corrections_second_half",
                              "le_1px_second_half") if k in per_seed[next(iter(per_seed))]}
            out.setdefault(cname, {})[mname] = entry
    return out


def blocks(values: list[float], block: int) -> np.ndarray:
    import warnings

    a = np.array(values, float)
    n = len(a) // block
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # a block of NaN only: NaN
        return np.array([np.nanmean(a[i * block:(i + 1) * block]) for i in range(n)])


def plot(results: dict[str, Any], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # This figure: the runs with DRIFT_CORRECTIONS corrections (the full controller's: plot_full).
    runs = {k: v for k, v in results.get("runs", {}).items() if parse_key(k)[2] == str(DRIFT_CORRECTIONS)}
    conds = [k for c in CONDITIONS if c != "none" for k in runs if parse_key(k)[0] == c]
    if not conds:
        raise ConfigError("fig11_long_drift.json", "no runs to plot; simulate first")
    reference = [v["frozen"] for k, v in runs.items() if parse_key(k)[0] == "none" and "frozen" in v]
    reference = max(reference, key=lambda r: len(next(iter(r.values()))["final_px"])) if reference else None
    fig, axes = plt.subplots(3, len(conds), figsize=(6.5 * len(conds), 11), squeeze=False, sharey="row")
    for j, cname in enumerate(conds):
        frozen = runs[cname].get("frozen", {})
        for mname, seeds in runs[cname].items():
            color = COLORS.get(mname, "k")
            for i, key in enumerate(("coarse_px", "final_px")):
                y = np.array([blocks(r[key], BLOCK) for r in seeds.values()])
                x = (np.arange(y.shape[1]) + 1) * BLOCK
                ax = axes[i, j]
                ax.plot(x, y.mean(axis=0), "-o", ms=3, color=color, label=f"{mname} ({len(seeds)} seeds)")
                if len(seeds) > 1:
                    ax.fill_between(x, y.min(axis=0), y.max(axis=0), color=color, alpha=0.12, lw=0)
            if mname != "frozen" and frozen:
                # Paired with the frozen map (same arm seed, same targets, same drift realisation).
                common = [s for s in seeds if s in frozen]
                d = np.array([blocks(seeds[s]["final_px"], BLOCK) - blocks(frozen[s]["final_px"], BLOCK)
                              for s in common])
                x = (np.arange(d.shape[1]) + 1) * BLOCK
                axes[2, j].plot(x, d.mean(axis=0), "-o", ms=3, color=color, label=mname)
                if len(common) > 1:
                    axes[2, j].fill_between(x, d.min(axis=0), d.max(axis=0), color=color, alpha=0.12, lw=0)
        if reference is not None:
            n = len(next(iter(next(iter(runs[cname].values())).values()))["final_px"])   # this column's length
            for i, key in enumerate(("coarse_px", "final_px")):
                y = np.array([blocks(r[key][:n], BLOCK) for r in reference.values()])
                x = (np.arange(y.shape[1]) + 1) * BLOCK
                axes[i, j].plot(x, y.mean(axis=0), "k--", lw=1, label=f"frozen, no drift ({len(reference)} seeds)")
        axes[2, j].axhline(0.0, color="k", lw=0.8)
        axes[2, j].set_title(f"after {DRIFT_CORRECTIONS} corrections, minus the frozen map's (paired per seed)",
                             fontsize=9)
        axes[2, j].set_xlabel(f"movements under drift (block means of {BLOCK})")
        axes[2, j].set_ylabel("difference (px); < 0: learning better")
        axes[2, j].grid(True, alpha=0.3)
        shown = runs[cname].get("frozen") or next(iter(runs[cname].values()))
        minutes = np.mean([r["time_s"][-1] for r in shown.values()]) / 60
        what = describe(parse_key(cname)[0])
        axes[0, j].set_title(f"{what}\ncoarse move", fontsize=9)
        axes[1, j].set_title(f"after {DRIFT_CORRECTIONS} corrections", fontsize=9)
        for i in range(2):
            ax = axes[i, j]
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            ax.set_xlabel(f"movements under drift (block means of {BLOCK}; {minutes:.0f} simulated min in all)")
            ax.axhline(1.0, color="k", lw=0.8, ls=":")
        axes[0, j].set_ylabel("error after the coarse move (px)")
        axes[1, j].set_ylabel(f"error after {DRIFT_CORRECTIONS} corrections (px)")
    axes[0, 0].legend(fontsize=7)
    axes[2, 0].legend(fontsize=7)
    fig.suptitle("TRN controller under long drift: frozen map vs continued learning "
                 "(mean over seeds, band min..max)", fontsize=10)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)


def plot_full(results: dict[str, Any], path: Path, targets: str = "nominal") -> None:
    """The runs with another corrections setting (``--corrections preset``: the full controller).

    One column per condition (and corrections setting); rows: the error at the end of
    each movement, the fraction of movements ending <= 1 px, and the corrective steps
    used; block means of ``BLOCK`` movements, mean over seeds, band = min..max over seeds.
    The no-drift reference (``none``, frozen, same corrections setting) is dashed.
    """
    import warnings

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = {k: v for k, v in results.get("runs", {}).items() if parse_key(k)[2] != str(DRIFT_CORRECTIONS)}
    # This figure's columns: the runs with these targets; the no-drift reference is the same
    # for both kinds of targets (without drift they coincide).
    conds = [k for c in CONDITIONS if c != "none" for k in runs
             if parse_key(k)[0] == c and targets_of_key(k) == targets]
    if not conds:
        conds = [k for k in runs if targets_of_key(k) == targets]      # only the reference so far
    if not conds:
        raise ConfigError("fig11_long_drift.json", "no runs with --corrections other than the default")

    def length(seeds: dict[str, Any]) -> int:
        return len(next(iter(seeds.values()))["final_px"])

    rows = (("coarse_px", "error after the coarse move (px):\nthe map itself"),
            ("final_px", "error at the end of the movement (px)"),
            ("le_1px", "fraction of movements ending <= 1 px"),
            ("n_corr", "corrective steps used (eq. [3])"),
            ("to_1px", "corrective steps to first reach <= 1 px\n(movements and seeds that did)"))
    fig, axes = plt.subplots(len(rows), len(conds), figsize=(max(6.5 * len(conds), 8), 16), squeeze=False,
                             sharey="row")
    for j, key in enumerate(conds):
        cname, moves, corr = parse_key(key)
        refs = [v["frozen"] for k, v in runs.items() if parse_key(k)[0] == "none" and parse_key(k)[2] == corr
                and "frozen" in v and k != key]
        ref = max(refs, key=length) if refs else None
        curves = [(m, seeds, COLORS.get(m, "k"), "-o", f"{m} ({len(seeds)} seeds)") for m, seeds in runs[key].items()]
        if ref is not None:
            curves.append(("reference", ref, "k", "--x", f"frozen, no drift ({len(ref)} seeds)"))
        n = length(next(iter(runs[key].values())))
        for mname, seeds, color, style, label in curves:
            for i, (what, _) in enumerate(rows):
                if what == "le_1px":
                    vals = [[float(v <= 1.0) if np.isfinite(v) else 0.0 for v in r["final_px"][:n]]
                            for r in seeds.values()]
                elif what == "to_1px":
                    if any(what not in r for r in seeds.values()):
                        continue
                    vals = [[v if v >= 0 else np.nan for v in r[what][:n]] for r in seeds.values()]
                else:
                    vals = [r[what][:n] for r in seeds.values()]
                y = np.array([blocks(v, BLOCK) for v in vals])
                x = (np.arange(y.shape[1]) + 1) * BLOCK
                ax = axes[i, j]
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)     # to_1px: blocks no seed reached
                    mean, lo, hi = np.nanmean(y, axis=0), np.nanmin(y, axis=0), np.nanmax(y, axis=0)
                ax.plot(x, mean, style, ms=3, lw=1.5 if style == "-o" else 1, color=color, label=label)
                if len(seeds) > 1:
                    ax.fill_between(x, lo, hi, color=color, alpha=0.12 if style == "-o" else 0.07, lw=0)
        shown = runs[key].get("frozen") or next(iter(runs[key].values()))
        minutes = np.mean([r["time_s"][-1] for r in shown.values()]) / 60
        what = describe(cname)
        if targets_of_key(key) == "reachable":
            what += ";\ntargets drawn with the arm's current gains (reachable now)"
        run0 = next(iter(shown.values()))
        cc = run0.get("corrections", {})
        axes[0, j].set_title(f"{what}; {moves} movements, {minutes:.0f} simulated min\n"
                             f"{corrections_label(corr)}: at most {cc.get('n_corrections', '?')}, "
                             f"stop at {cc.get('tolerance_px', '?')} px", fontsize=9)
        axes[0, j].set_yscale("log")
        axes[1, j].set_yscale("log")
        axes[1, j].axhline(1.0, color="k", lw=0.8, ls=":")
        axes[2, j].set_ylim(-0.02, 1.02)
        if cc.get("n_corrections"):
            axes[3, j].axhline(cc["n_corrections"], color="k", lw=0.8, ls=":")
            axes[3, j].set_ylim(0, cc["n_corrections"] + 0.5)
            axes[4, j].set_ylim(0, cc["n_corrections"] + 0.5)
        axes[0, j].legend(fontsize=7)
        for i, (_, ylabel) in enumerate(rows):
            axes[i, j].grid(True, which="both", alpha=0.3)
            axes[i, j].set_ylabel(ylabel)
        axes[-1, j].set_xlabel(f"movements under drift (block means of {BLOCK})")
    fig.suptitle("TRN controller with the full Fig. 11 feedback under long drift:\nfrozen map vs continued "
                 "learning (mean over seeds, band min..max)", fontsize=10)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--condition", nargs="+", choices=list(CONDITIONS), default=list(CONDITIONS))
    ap.add_argument("--modes", nargs="+", choices=list(MODES), default=list(MODES))
    ap.add_argument("--moves", type=int, default=DEFAULT_MOVES, help="goal-directed movements under drift per run")
    ap.add_argument("--corrections", type=corrections_arg, default=str(DRIFT_CORRECTIONS), metavar="N|preset",
                    help=f"corrections of eq. [3] per movement (default {DRIFT_CORRECTIONS}); 'preset': the "
                         "controller preset's own n_corrections (the full Fig. 11 controller)")
    ap.add_argument("--targets", choices=("nominal", "reachable"), default="nominal",
                    help="nominal: targets drawn on the fresh arm (default); reachable: each drawn, when "
                         "shown, on an arm with the drifting arm's current gains (stored under '/t=reachable')")
    ap.add_argument("--maps", type=Path, default=MAPS, help="folder of map_s<seed>/controller.npz")
    ap.add_argument("--replot", action="store_true", help="draw from the JSON without simulating")
    ap.add_argument("--fresh", action="store_true", help="start a new JSON instead of merging into it")
    args = ap.parse_args()
    if args.moves < BLOCK:
        raise SystemExit(f"--moves must be >= {BLOCK}")
    cache = OUT / "fig11_long_drift.json"
    results = json.loads(cache.read_text()) if cache.is_file() and not args.fresh else {}
    if not args.replot:
        simulate(args, results)
    elif results:
        for modes in results.get("runs", {}).values():
            for seeds in modes.values():
                for run in seeds.values():
                    run["summary"] = summary(run)
        write(results)       # the summaries and the table, recomputed from the runs
    plot(results, OUT / "fig11_long_drift.png")
    log(f"wrote {OUT / 'fig11_long_drift.png'}")
    keys = [k for k in results.get("runs", {}) if parse_key(k)[2] != str(DRIFT_CORRECTIONS)]
    if any(targets_of_key(k) == "nominal" for k in keys):
        plot_full(results, OUT / "fig11_long_drift_full.png")
        log(f"wrote {OUT / 'fig11_long_drift_full.png'}")
    if any(targets_of_key(k) == "reachable" for k in keys):
        plot_full(results, OUT / "fig11_long_drift_reachable.png", "reachable")
        log(f"wrote {OUT / 'fig11_long_drift_reachable.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
