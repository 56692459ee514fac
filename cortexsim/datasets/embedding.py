"""Delay-coordinate embedding: inputs from the past of a series, a target from its future."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..validation import check_int


def delay_embed(series: np.ndarray, dim: int = 4, lag: int = 6, horizon: int = 85,
                return_times: bool = False) -> tuple[np.ndarray, ...]:
    """Inputs ``X[i] = (x(t), x(t - lag), ..., x(t - (dim - 1) lag))`` and targets ``y[i] = x(t + horizon)``.

    The standard Mackey-Glass benchmark (Lapedes & Farber 1987; Moody & Darken 1989;
    Martinetz, Berkovich & Schulten 1993): dim = 4, lag = 6, horizon = 85.  t runs over
    every index with all of them inside the series, t = (dim - 1) lag, ..., len - 1 - horizon.
    ``horizon = 0`` gives the target x(t) itself.  A 2-D ``series`` (T, C) embeds every
    channel: X has dim * C columns (all channels at t, then at t - lag, ...), y is (n, C).
    ``return_times``: also return the t of each row.
    """
    x = np.asarray(series, np.float64)
    if x.ndim not in (1, 2) or not np.all(np.isfinite(x)):
        raise ConfigError("series", f"must be a finite 1-D or 2-D array, got shape {x.shape}")
    check_int(dim, "dim", 1)
    check_int(lag, "lag", 1)
    check_int(horizon, "horizon", 0)
    first = (dim - 1) * lag
    t = np.arange(first, x.shape[0] - horizon)
    if t.size == 0:
        raise ConfigError("series", f"has {x.shape[0]} samples; dim={dim}, lag={lag}, horizon={horizon} "
                                    f"need more than {first + horizon}")
    cols = [x[t - k * lag] for k in range(dim)]
    X = np.stack(cols, axis=1) if x.ndim == 1 else np.concatenate(cols, axis=1)
    y = x[t + horizon]
    return (X, y, t) if return_times else (X, y)
