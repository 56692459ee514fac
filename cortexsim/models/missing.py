"""Data with missing values (NaN) for the SOM's ``missing="ignore"``.

A NaN component is missing; everything else must be a finite number.  A row
needs at least one present value among the compared (matched) columns, since
its winner is chosen on those alone (:mod:`cortexsim.kernels.som_missing`),
and every column needs one present value somewhere, since the initial weights
are placed from the data.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import ConfigError
from ..features.base import ArraySource
from ..validation import check_array

MISSING = ("error", "ignore")


def check_array_missing(X, name: str = "X", n_features: int | Sequence[int] | None = None,
                        n_compared: int | None = None) -> np.ndarray:
    """``X`` as a non-empty 2-D float32 array whose missing values are NaN: as
    :func:`cortexsim.validation.check_array`, but NaN allowed; infinities refused, and rows
    whose first ``n_compared`` columns (None: all) are all NaN refused."""
    try:
        with np.errstate(over="ignore"):
            x = np.asarray(X, dtype=np.float32)
    except (TypeError, ValueError, OverflowError):
        x = None
    if x is None or x.ndim != 2 or np.iscomplexobj(X):
        return check_array(X, name, n_features)  # raises its usual message
    nan = np.isnan(x)
    check_array(np.where(nan, np.float32(0), x), name, n_features)  # shape, width, infinities
    if x.shape[1] and nan.any():
        m = x.shape[1] if n_compared is None else min(n_compared, x.shape[1])
        empty = nan[:, :m].all(axis=1)
        if empty.any():
            row = int(np.flatnonzero(empty)[0])
            what = "all its values" if m == x.shape[1] else f"all of its first {m} (compared) values"
            raise ConfigError(name, f"row {row} has {what} missing (NaN): a sample needs at least one "
                                    f"present value to find its winner; drop such rows "
                                    f"({int(empty.sum())} of {x.shape[0]})")
    return x


def check_columns_present(x: np.ndarray, name: str = "X") -> None:
    """Refuse a column that is NaN in every row (nothing could place its initial weights)."""
    absent = np.isnan(x).all(axis=0)
    if absent.any():
        col = int(np.flatnonzero(absent)[0])
        raise ConfigError(name, f"column {col} is missing (NaN) in every row, so the data cannot place "
                                f"its initial weights; drop it or pass init as an array of weights")


def fill_missing(x: np.ndarray) -> np.ndarray:
    """``x`` with each NaN replaced by its column's mean over the present values."""
    nan = np.isnan(x)
    if not nan.any():
        return x
    check_columns_present(x)
    means = np.where(nan, 0.0, x).sum(axis=0, dtype=np.float64) / (~nan).sum(axis=0)
    return np.where(nan, means, x).astype(x.dtype)


class MissingArraySource(ArraySource):
    """An :class:`~cortexsim.features.base.ArraySource` whose rows may hold NaN (missing values;
    ``data`` checked by :func:`check_array_missing`); the range that places random initial
    weights is taken over the present values."""

    def __init__(self, data: np.ndarray, periods: Sequence[float | None] | None = None):
        x = np.asarray(data, dtype=np.float32)
        self.data = x
        self.dim = x.shape[1]
        self.periods = None if periods is None else tuple(periods)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        check_columns_present(self.data)
        lo, hi = np.nanmin(self.data, axis=0), np.nanmax(self.data, axis=0)
        if self.periods is not None:
            for k, p in enumerate(self.periods):
                if p:
                    lo[k], hi[k] = 0.0, p
        return lo, hi
