"""Parameter grids of a sweep: ``--param PATH=start:stop:n`` specs and their points.

A sweep is the Cartesian product of its parameter axes times ``K`` seeds.  Each
point has a *key*, a canonical text such as ``features.z=2.5,train.sigma=2__seed=0``,
that names its row in the results table and its run folder, so that a resumed
sweep recognises the points it has already done.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import ConfigError

PARAM_FORM = "PATH=start:stop:n (n evenly spaced values, ends included) or PATH=v1,v2,... (a list)"
_PATH = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)+$")


def format_value(v: Any) -> str:
    """Short, stable text of a grid value (6 significant digits for floats)."""
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return format(float(v), ".6g")
    return str(v)


def _number(text: str, spec: str) -> int | float:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        x = float(text)
    except ValueError:
        raise ConfigError("--param", f"{spec!r}: {text!r} is not a number; allowed: {PARAM_FORM}") from None
    if not np.isfinite(x):
        raise ConfigError("--param", f"{spec!r}: {text!r} is not finite; allowed: {PARAM_FORM}")
    return x


@dataclass(frozen=True)
class ParamAxis:
    """One swept preset field: its dotted ``path`` and the ``values`` it takes."""

    path: str
    values: tuple[Any, ...]

    def to_json(self) -> dict[str, Any]:
        return {"path": self.path, "values": list(self.values)}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> "ParamAxis":
        return cls(d["path"], tuple(d["values"]))


def parse_param(spec: str) -> ParamAxis:
    """Parse ``PATH=start:stop:n`` (linspace) or ``PATH=v1,v2,...``.

    Integer ends with integral steps give integers (so ``train.n_steps=1000:3000:3``
    stays an int field); otherwise floats.
    """
    if "=" not in spec:
        raise ConfigError("--param", f"{spec!r} has no '='; allowed: {PARAM_FORM}")
    path, _, rhs = spec.partition("=")
    path = path.strip()
    if not _PATH.match(path):
        raise ConfigError("--param", f"{spec!r}: {path!r} is not a dotted preset path like features.z; "
                          f"allowed: {PARAM_FORM}")
    rhs = rhs.strip()
    if ":" in rhs:
        parts = rhs.split(":")
        if len(parts) != 3:
            raise ConfigError("--param", f"{spec!r}: a range needs exactly start:stop:n; allowed: {PARAM_FORM}")
        start, stop = _number(parts[0], spec), _number(parts[1], spec)
        try:
            n = int(parts[2])
        except ValueError:
            n = 0
        if n < 1:
            raise ConfigError("--param", f"{spec!r}: n must be an integer >= 1; allowed: {PARAM_FORM}")
        if n == 1 and start != stop:
            raise ConfigError("--param", f"{spec!r}: n = 1 needs start == stop; allowed: {PARAM_FORM}")
        vals = np.linspace(float(start), float(stop), n)
        if isinstance(start, int) and isinstance(stop, int) and np.allclose(vals, np.round(vals)):
            values: tuple[Any, ...] = tuple(int(round(v)) for v in vals)
        else:
            values = tuple(float(v) for v in vals)
    else:
        items = [s.strip() for s in rhs.split(",") if s.strip()]
        if not items:
            raise ConfigError("--param", f"{spec!r} has no values; allowed: {PARAM_FORM}")
        values = tuple(_value(s, spec) for s in items)
    if len({format_value(v) for v in values}) != len(values):
        raise ConfigError("--param", f"{spec!r} gives repeated values {list(values)}; allowed: {PARAM_FORM}")
    return ParamAxis(path, values)


def _value(text: str, spec: str) -> Any:
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return _number(text, spec)
    except ConfigError:
        return text  # a string field (e.g. features.z_mode=binary,uniform)


@dataclass(frozen=True)
class SweepPoint:
    """One run of a sweep: preset ``overrides`` (dotted path -> value) and a ``seed``."""

    overrides: tuple[tuple[str, Any], ...]
    seed: int

    @property
    def key(self) -> str:
        body = ",".join(f"{p}={format_value(v)}" for p, v in self.overrides)
        return f"{body}__seed={self.seed}" if body else f"seed={self.seed}"

    @property
    def folder(self) -> str:
        """A file-system-safe folder name derived from the key."""
        return re.sub(r"[^A-Za-z0-9_.=,+-]", "_", self.key)

    def as_overrides(self) -> dict[str, Any]:
        return {**dict(self.overrides), "experiment.seed": self.seed}


def grid_points(axes: Sequence[ParamAxis], seeds: Sequence[int]) -> list[SweepPoint]:
    """All points: the product of the axes (first axis slowest) times the seeds."""
    paths = [a.path for a in axes]
    if len(set(paths)) != len(paths):
        raise ConfigError("--param", f"the same path is swept twice: {paths}")
    if "experiment.seed" in paths:
        raise ConfigError("--param", "experiment.seed is set by --seeds K (seeds base, base+1, ...), not swept")
    pts = [SweepPoint(tuple(zip(paths, combo)), int(s))
           for combo in itertools.product(*(a.values for a in axes)) for s in seeds]
    keys = [p.key for p in pts]
    if len(set(keys)) != len(keys):
        raise ConfigError("--param", "two grid points print alike at 6 significant digits; use coarser values")
    return pts
