"""The long-drift runs on disk: one JSON file of records with structured keys.

A run of :mod:`cortexsim.robot.experiments.drift` is identified by a
:class:`RunKey` (drift condition, movements, corrections setting, how the targets
were drawn), the continued-learning mode and the seed.  The file holds a list of
records ``{"condition", "moves", "corrections", "targets", "mode", "seed", "run"}``
and the winner statistics ``{"seed", "moves", "stats"}``, so that a reader
filters by fields, never by parsing a name.

Several processes may simulate into one file (different conditions or seeds at
once): :meth:`DriftStore.put` reads the file, adds its run and writes it back,
holding the folder's lock (:func:`cortexsim.io.folder_lock`) throughout, and
writes atomically, so no process loses another's runs and a reader never sees
half a file.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Iterator

from ...io import json_default, atomic_write_text, folder_lock

#: the file name of the store in a figure output folder
STORE_FILE = "fig11_long_drift_runs.json"
#: the settings a key has unless it says otherwise
DEFAULT_MOVES, DEFAULT_CORRECTIONS, DEFAULT_TARGETS = 120, "3", "nominal"
FORMAT = 2          # 1: the layout with string keys ("<condition>@<moves>/c=<corr>/t=<targets>")
LOCK_WAIT_S = 600.0


@dataclass(frozen=True)
class RunKey:
    """Which experiment a run belongs to.

    ``condition``: a name of :data:`~cortexsim.robot.experiments.drift.CONDITIONS`;
    ``moves``: goal-directed movements per run; ``corrections``: corrections of
    eq. [3] per movement, a number as a string or ``"preset"`` (the map's own
    setting); ``targets``: ``"nominal"`` (drawn on the fresh arm) or
    ``"reachable"`` (drawn with the drifting arm's current gains).
    """

    condition: str
    moves: int = DEFAULT_MOVES
    corrections: str = DEFAULT_CORRECTIONS
    targets: str = DEFAULT_TARGETS

    def label(self) -> str:
        """A short name for logs and legends, e.g. ``slow, 480 movements, preset corrections, reachable``."""
        return f"{self.condition}, {self.moves} movements, {self.corrections} corrections, {self.targets} targets"

    @classmethod
    def from_record(cls, rec: dict[str, Any]) -> "RunKey":
        return cls(rec["condition"], int(rec["moves"]), str(rec["corrections"]), rec["targets"])

    @classmethod
    def from_legacy(cls, key: str) -> "RunKey":
        """The key of a format-1 name ``<condition>[@<moves>][/c=<corrections>][/t=<targets>]``."""
        key, _, targets = key.partition("/t=")
        base, _, corr = key.partition("/c=")
        cname, _, moves = base.partition("@")
        return cls(cname, int(moves) if moves else DEFAULT_MOVES, corr or DEFAULT_CORRECTIONS,
                   targets or DEFAULT_TARGETS)


Runs = dict[str, dict[int, dict[str, Any]]]     # mode -> seed -> run


class DriftStore:
    """The runs of one store file (``path``; it need not exist yet).

    The file is read when the store is opened and re-read by :meth:`reload`
    and by every :meth:`put`; queries answer from what was read last.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.records: list[dict[str, Any]] = []
        self.winners: list[dict[str, Any]] = []
        self.reload()

    # -- reading ------------------------------------------------------------
    def reload(self) -> None:
        """Read the file again (an absent file is an empty store)."""
        data = json.loads(self.path.read_text()) if self.path.is_file() else {}
        self.records, self.winners = parse(data)

    def keys(self) -> list[RunKey]:
        """The keys present, in the order they were first stored."""
        return list(dict.fromkeys(RunKey.from_record(r) for r in self.records))

    def runs(self, key: RunKey) -> Runs:
        """The runs of ``key``: mode -> seed -> run (modes and seeds in the order stored)."""
        out: Runs = {}
        for r in self.records:
            if RunKey.from_record(r) == key:
                out.setdefault(r["mode"], {})[int(r["seed"])] = r["run"]
        for mode, seeds in out.items():
            out[mode] = dict(sorted(seeds.items()))
        return out

    def select(self, **fields: Any) -> Iterator[tuple[RunKey, Runs]]:
        """The keys whose fields equal ``fields`` (e.g. ``corrections="preset"``), with their runs."""
        for key in self.keys():
            if all(getattr(key, f) == v for f, v in fields.items()):
                yield key, self.runs(key)

    def has(self, key: RunKey, mode: str, seed: int) -> bool:
        return any(RunKey.from_record(r) == key and r["mode"] == mode and int(r["seed"]) == seed
                   for r in self.records)

    # -- writing ------------------------------------------------------------
    def put(self, key: RunKey, mode: str, seed: int, run: dict[str, Any],
            winners: dict[str, Any] | None = None) -> None:
        """Store one run (replacing the same key, mode and seed) and the seed's winner statistics.

        Under the folder's lock: read what other processes wrote, add this run, write.
        """
        rec = {**asdict(key), "mode": mode, "seed": int(seed), "run": run}
        with folder_lock(self.path.parent, wait_s=LOCK_WAIT_S):
            self.reload()
            for i, r in enumerate(self.records):
                if RunKey.from_record(r) == key and r["mode"] == mode and int(r["seed"]) == int(seed):
                    self.records[i] = rec
                    break
            else:
                self.records.append(rec)
            if winners is not None:
                self.winners = [w for w in self.winners
                                if (w["seed"], w["moves"]) != (int(seed), key.moves)]
                self.winners.append({"seed": int(seed), "moves": key.moves, "stats": winners})
            self._write()

    def clear(self) -> None:
        """Empty the store (its file then holds no runs)."""
        with folder_lock(self.path.parent, wait_s=LOCK_WAIT_S):
            self.records, self.winners = [], []
            self._write()

    def _write(self) -> None:
        data = {"format": FORMAT, "records": self.records, "winners": self.winners}
        # Compact (no indent): the per-movement lists make the file large.
        atomic_write_text(self.path, json.dumps(data, separators=(",", ":"), default=json_default) + "\n")


def parse(data: dict[str, Any]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """(records, winners) of a store file's content, of either format.

    Format 1 (``fig11_long_drift.json`` before the store had its own file) nests
    the runs as ``runs[<key name>][<mode>][<seed>]`` and the winners as
    ``winners["<seed>@<moves>"]``; its per-run ``summary`` is dropped (it is
    recomputed from the run).
    """
    if data.get("format", 1) >= 2:
        return list(data.get("records", [])), list(data.get("winners", []))
    records = []
    for name, modes in data.get("runs", {}).items():
        key = asdict(RunKey.from_legacy(name))
        for mode, seeds in modes.items():
            for seed, run in seeds.items():
                run = {k: v for k, v in run.items() if k != "summary"}
                records.append({**key, "mode": mode, "seed": int(seed), "run": run})
    winners = []
    for name, stats in data.get("winners", {}).items():
        seed, _, moves = name.partition("@")
        winners.append({"seed": int(seed), "moves": int(moves), "stats": stats})
    return records, winners


def open_store(folder: str | Path) -> DriftStore:
    """The store in a figure output folder (``<folder>/``:data:`STORE_FILE`).

    This is how a figure reads the long-drift runs, e.g. Fig. 11 panel (c):
    ``open_store(out).runs(RunKey("slow", 480, "preset", "reachable"))``.
    """
    return DriftStore(Path(folder) / STORE_FILE)
