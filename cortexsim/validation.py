"""Checks of the estimators' parameters and data, shared by every model.

Each check returns the value in its canonical type or raises
:class:`~cortexsim.errors.ConfigError` naming the parameter and what is
allowed, so a bad argument never surfaces as a traceback from numpy or Taichi.
The preset files have their own declarative checks (:mod:`cortexsim.config`);
these are for the Python API.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .errors import BackendError, ConfigError
from .schedules import ExponentialSchedule


def _num_text(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{_num_text(low)}, {_num_text(high)}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {_num_text(low)}"
    if high is not None:
        return f"{'<' if high_open else '<='} {_num_text(high)}"
    return ""


def _in_range(x: float, low: float | None, high: float | None, low_open: bool, high_open: bool) -> bool:
    # written so that NaN fails every comparison and so is out of range
    if low is not None and not (x > low if low_open else x >= low):
        return False
    return high is None or (x < high if high_open else x <= high)


def check_int(value: Any, name: str, low: int | None = None, high: int | None = None) -> int:
    """``value`` as an int within [low, high]; bools and floats (even 3.0) are refused."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not ok or not _in_range(int(value), low, high, False, False):
        rng = _range_text(low, high, False, False)
        raise ConfigError(name, f"must be an integer{' ' + rng if rng else ''}, got {value!r}")
    return int(value)


def check_number(value: Any, name: str, low: float | None = None, high: float | None = None, *,
                 low_open: bool = False, high_open: bool = False) -> float:
    """``value`` as a finite float within the given range (``low_open``: excluding ``low``)."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
    try:
        x = float(value) if ok else math.nan
    except OverflowError:  # an integer beyond any float
        x = math.inf
    if not math.isfinite(x) or not _in_range(x, low, high, low_open, high_open):
        rng = _range_text(low, high, low_open, high_open)
        raise ConfigError(name, f"must be a finite number{' ' + rng if rng else ''}, got {value!r}")
    return x


def check_choice(value: Any, name: str, choices: Sequence[Any]) -> Any:
    """``value`` if it is one of ``choices``."""
    if not any(value is c or (type(value) is type(c) and value == c) for c in choices):
        raise ConfigError(name, f"must be one of {', '.join(repr(c) for c in choices)}, got {value!r}")
    return value


def check_optional_int(value: Any, name: str, low: int = 1) -> int | None:
    """None, or an integer >= ``low`` (e.g. ``dim``, ``n_match``)."""
    if value is None:
        return None
    try:
        return check_int(value, name, low)
    except ConfigError:
        raise ConfigError(name, f"must be None or an integer >= {low}, got {value!r}") from None


def check_seed(value: Any, name: str = "random_state") -> int | None:
    """A seed: None (fresh entropy) or an integer >= 0."""
    return check_optional_int(value, name, 0)


def check_arch(value: Any, name: str = "arch") -> str | None:
    """None (the environment's choice) or a Taichi backend name."""
    if value is None:
        return None
    from .backend import ARCH_NAMES, requested_arch

    try:
        if not isinstance(value, str):
            raise BackendError(name)
        requested_arch(value)
    except BackendError:
        raise ConfigError(name, f"must be None or one of {', '.join(ARCH_NAMES)}, got {value!r}") from None
    return value


def check_periods(value: Any, name: str = "periods") -> tuple[float | None, ...] | None:
    """None, or per input dimension a period (a finite number > 0) or None (0 also means none)."""
    if value is None:
        return None
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise ConfigError(name, f"must be None or a sequence of periods (numbers > 0 or None), got {value!r}")
    out = tuple(value)
    for i, p in enumerate(out):
        if p is not None:
            check_number(p, f"{name}[{i}]", 0.0)
    return out


def check_schedule(value: Any, name: str, n_steps: int, high: float | None = None) -> ExponentialSchedule:
    """An exponential schedule from a number or an (initial, final) pair, both > 0 (and <= ``high``)."""
    if isinstance(value, (str, bytes, bool, np.bool_)):  # "12" would otherwise read as (1, 2)
        raise ConfigError(name, f"must be a number or an (initial, final) pair, got {value!r}")
    schedule = ExponentialSchedule.from_value(value, n_steps, name)
    if high is not None and max(schedule.initial, schedule.final) > high:
        raise ConfigError(name, f"values must be in (0, {high:g}], got {value!r}")
    return schedule


def check_shape(value: Any, name: str = "shape") -> tuple[int, int]:
    """A sheet shape: two integers >= 1."""
    try:
        items = tuple(value)
    except TypeError:
        items = ()
    if len(items) != 2:
        raise ConfigError(name, f"must be (height, width), got {value!r}")
    try:
        return check_int(items[0], name, 1), check_int(items[1], name, 1)
    except ConfigError:
        raise ConfigError(name, f"must be two integers >= 1, got {value!r}") from None


def check_array(X: Any, name: str = "X", n_features: int | Sequence[int] | None = None,
                dtype: type = np.float32) -> np.ndarray:
    """``X`` as a finite, non-empty 2-D ``dtype`` array, with ``n_features`` columns if given.

    ``n_features`` may list several allowed widths (a SOM's matched dimensions
    or all of them).  A single sample is ``X[None, :]``: 1-D input is refused
    rather than guessed to be a row or a column.
    """
    if hasattr(X, "toarray") and hasattr(X, "nnz"):  # scipy.sparse, without importing it
        raise ConfigError(name, "sparse input is not supported; pass a dense array (X.toarray())")
    try:
        is_complex = np.iscomplexobj(X)
    except (TypeError, ValueError):  # ragged or odd input: refused below
        is_complex = False
    if is_complex:
        raise ConfigError(name, "Complex data not supported; pass real numbers")
    try:
        with np.errstate(over="ignore"):  # a number beyond dtype becomes inf, refused below
            x = np.asarray(X, dtype=dtype)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(name, f"must be a 2-D array of real numbers, got {type(X).__name__}") from None
    if x.ndim != 2:
        hint = ". Reshape your data: one sample is X[None, :], one feature X[:, None]" if x.ndim == 1 else ""
        raise ConfigError(name, f"must be a 2-D array (n_samples, n_features), got shape {x.shape}{hint}")
    for axis, what in ((0, "sample"), (1, "feature")):
        if x.shape[axis] == 0:
            raise ConfigError(name, f"has 0 {what}(s) (shape={x.shape}) while a minimum of 1 is required.")
    if n_features is not None:
        allowed = (n_features,) if isinstance(n_features, int) else tuple(n_features)
        if x.shape[1] not in allowed:
            want = " or ".join(str(n) for n in allowed)
            raise ConfigError(name, f"must have {want} columns (features), got {x.shape[1]}")
    bad = ~np.isfinite(x)
    if bad.any():
        row = int(np.argwhere(bad)[0][0])
        raise ConfigError(name, f"contains NaN or infinite values, or numbers too large for "
                                f"{np.dtype(dtype).name} (first at row {row})")
    return x


def check_init(value: Any, choices: Sequence[str], n_rows: int, n_features: int | None = None,
               name: str = "init") -> str | np.ndarray:
    """An initialisation: one of ``choices``, or an (n_rows, D) array of initial weights
    (finite float32, D = ``n_features`` if given)."""
    if isinstance(value, str):
        return check_choice(value, name, choices)
    w = check_array(value, name, n_features)
    if w.shape[0] != n_rows:
        raise ConfigError(name, f"must be one of {', '.join(repr(c) for c in choices)} or an array of "
                                f"{n_rows} rows (one per unit), got shape {w.shape}")
    return w


#: Largest seed, step count or other count a command-line option takes: 64-bit, as numpy needs.
MAX_COUNT = 2 ** 63 - 1


def check_output_folder(path: str | Path, option: str = "--out") -> Path:
    """A folder that exists or can be made: refuse a file, a path under a file, or no write permission.

    Checked before long work starts, so a run never fails at its first write.
    """
    p = Path(path)
    for q in (p, *p.absolute().parents):
        if q.exists():
            if not q.is_dir():
                raise ConfigError(option, f"{q} is a file, not a folder")
            if not os.access(q, os.W_OK | os.X_OK):
                raise ConfigError(option, f"cannot write in {q} (no permission, or a read-only file system)")
            break
    return p


def check_output_file(path: str | Path, option: str = "--out") -> Path:
    """A file that can be written: not a folder, and in a folder that exists or can be made."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(option, f"{p} is a folder; give a file name")
    check_output_folder(p.absolute().parent, option)
    return p
