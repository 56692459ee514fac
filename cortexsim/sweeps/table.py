"""The sweep's results table: one row per grid point, CSV or Parquet, written atomically.

Columns: ``key``, the swept parameters, ``seed``, ``status`` (``complete`` or
``failed``), ``error`` (the failure, empty when complete), ``run_dir`` and the
order parameters.  Rows are keyed by the point key, so a rerun point replaces
its old (failed) row and the table holds every point at most once.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any, Iterable, Sequence

from ..errors import ConfigError
from ..io import atomic_write_bytes, atomic_write_text

FORMATS = ("csv", "parquet")
LEAD_COLUMNS = ("key", "seed", "status", "error", "run_dir")


def table_path(sweep_dir: Path, fmt: str) -> Path:
    return Path(sweep_dir) / f"results.{fmt}"


def _columns(rows: Sequence[dict[str, Any]], param_paths: Sequence[str]) -> list[str]:
    cols = ["key", *param_paths, "seed", "status", "error", "run_dir"]
    for r in rows:
        for c in r:
            if c not in cols:
                cols.append(c)
    return cols


def write_table(path: Path, rows: Iterable[dict[str, Any]], param_paths: Sequence[str]) -> Path:
    """Write ``rows`` (in the given order) to ``path`` (.csv or .parquet) atomically."""
    rows = list(rows)
    cols = _columns(rows, param_paths)
    if path.suffix == ".parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ConfigError("--table", "parquet needs pyarrow (pip install pyarrow); allowed: csv, parquet") from None
        tbl = pa.Table.from_pylist([{c: r.get(c) for c in cols} for r in rows])
        buf = pa.BufferOutputStream()
        pq.write_table(tbl, buf)
        return atomic_write_bytes(path, buf.getvalue().to_pybytes())
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=cols, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({c: ("" if r.get(c) is None else r.get(c)) for c in cols})
    return atomic_write_text(path, out.getvalue())


def _parse_cell(text: str) -> Any:
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    if text in ("True", "False", "true", "false"):
        return text.lower() == "true"
    return text


def read_table(path: Path) -> list[dict[str, Any]]:
    """The rows of a table written by :func:`write_table` ([] when it does not exist)."""
    path = Path(path)
    if not path.is_file():
        return []
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        rows = pq.read_table(path).to_pylist()
        return [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()} for r in rows]
    with path.open(newline="") as fh:
        return [{k: _parse_cell(v) for k, v in r.items()} for r in csv.DictReader(fh)]
