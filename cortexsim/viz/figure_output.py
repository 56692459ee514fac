"""Where and how the figure scripts in ``figures/`` write their results.

One rule for every script ``figures/<name>.py``:

* its pictures are ``<name>.png`` and, for a figure of several pictures,
  ``<name>_<part>.png``; each picture has a JSON record of the same stem
  (``<name>.json``, ``<name>_<part>.json``) holding what the figure shows
  (its numbers) and how it was made: ``config``, ``seed``, ``backend``
  (the compute arch and matplotlib's backend) and ``versions``;
* they go to one folder: ``figures/output`` next to the script, or ``--out DIR``
  (every script accepts it, and ``--quick``: tiny sizes, a smoke run, written into
  a temporary folder unless ``--out`` is given);
* long simulations that a script keeps for reuse (trained maps, sweeps) go to
  :func:`work_dir`: ``runs/<name>`` in the checkout, or inside ``--out`` for a
  quick run, so that a smoke pass never touches the real caches.

:func:`save` writes a picture and its record; :func:`load` is how one figure
reads another's published numbers (never by opening the other's files by name).
Both files are written atomically (:mod:`cortexsim.io`): the PNG is rendered in
memory first, so a failed drawing writes nothing, and the JSON is written last,
so a record on disk always belongs to a complete picture.
"""

from __future__ import annotations

import argparse
import io
import json
import tempfile
from pathlib import Path
from typing import Any, Mapping

from ..io import atomic_write_bytes, atomic_write_json, versions

#: keys every record must have (``None`` where a figure has no seed or no config)
REQUIRED = ("config", "seed")


def figure_name(script: str | Path) -> str:
    """The figure's name: its script's file name without ``.py``."""
    return Path(script).stem


def default_dir(script: str | Path) -> Path:
    """``output/`` beside the script (``figures/output`` for ``figures/<name>.py``)."""
    return Path(script).resolve().parent / "output"


def quick_dir(script: str | Path) -> Path:
    """Where a ``--quick`` run without ``--out`` writes: a folder in the system's temporary
    directory, so that a smoke run never replaces the published pictures or their data."""
    return Path(tempfile.gettempdir()) / "cortexsim-quick" / figure_name(script)


class FigureParser(argparse.ArgumentParser):
    """An argument parser whose ``--out`` defaults to :func:`default_dir`, or to
    :func:`quick_dir` with ``--quick``."""

    def __init__(self, script: str | Path, **kwargs: Any):
        super().__init__(**kwargs)
        self.script = script

    def parse_args(self, args=None, namespace=None):  # type: ignore[override]
        ns = super().parse_args(args, namespace)
        if ns.out is None:
            ns.out = quick_dir(self.script) if ns.quick else default_dir(self.script)
            if ns.quick:
                print(f"--quick: writing into {ns.out}", flush=True)
        return ns


def figure_parser(script: str | Path, doc: str | None, quick: str) -> argparse.ArgumentParser:
    """An argument parser with the two options every figure script has.

    ``--out DIR``: the output folder (default :func:`default_dir`; with ``--quick``,
    :func:`quick_dir`); ``--quick``: tiny sizes, for a smoke run of the script
    (``quick`` says which, in the help).  The description is the first line of ``doc``.
    """
    ap = FigureParser(script, prog=Path(script).name,
                      description=(doc or "").strip().splitlines()[0] if doc else None)
    ap.add_argument("--out", type=Path, default=None,
                    help=f"output folder (default: {default_dir(script)}; with --quick: {quick_dir(script)})")
    ap.add_argument("--quick", action="store_true", help=f"a smoke run with tiny sizes: {quick}")
    return ap


def work_dir(script: str | Path, out: str | Path, quick: bool) -> Path:
    """The folder for a script's reusable simulations (not created here).

    ``runs/<name>`` in the checkout above ``figures/`` (ignored by git), or
    ``<out>/work/<name>`` for a ``--quick`` run.
    """
    name = figure_name(script)
    if quick:
        return Path(out) / "work" / name
    return Path(script).resolve().parent.parent / "runs" / name


def _backend(arch: Any) -> dict[str, Any]:
    import matplotlib

    return {"arch": arch, "matplotlib": matplotlib.get_backend()}


def _versions() -> dict[str, str]:
    import matplotlib

    return {**versions(), "matplotlib": matplotlib.__version__}


def record(name: str, meta: Mapping[str, Any]) -> dict[str, Any]:
    """The JSON record of picture ``name``: ``meta`` with the provenance added.

    ``meta`` must hold ``config`` and ``seed``; an ``arch`` entry moves into
    ``backend`` (without one: the arch Taichi was initialised on in this process,
    None if it never was).  Everything else in ``meta`` (the figure's numbers) is kept as
    given, after the provenance keys ``figure`` and ``image``.
    """
    missing = [k for k in REQUIRED if k not in meta]
    if missing:
        raise ValueError(f"figure {name}: the record needs {', '.join(missing)} (None if there is none)")
    body = dict(meta)
    arch = body.pop("arch", None)
    if arch is None:
        from ..backend import current_arch

        arch = current_arch()
    return {"figure": name, "image": f"{name}.png", **body, "backend": _backend(arch), "versions": _versions()}


def save(fig: Any, name: str, meta: Mapping[str, Any], out: str | Path, *, dpi: float = 110,
         close: bool = True, **savefig_kwargs: Any) -> tuple[Path, Path]:
    """Write ``<out>/<name>.png`` and ``<out>/<name>.json``; return both paths.

    ``fig``: a matplotlib figure, rendered at ``dpi`` (further ``savefig``
    arguments, e.g. ``bbox_inches="tight"``, pass through) and closed afterwards
    unless ``close`` is false.  ``meta``: see :func:`record`.  The PNG is
    rendered before anything is written, and the JSON written after the PNG.
    """
    out = Path(out)
    rec = record(name, meta)
    buf = io.BytesIO()
    savefig_kwargs.setdefault("format", "png")
    fig.savefig(buf, dpi=dpi, **savefig_kwargs)
    if close:
        import matplotlib.pyplot as plt

        plt.close(fig)
    png = atomic_write_bytes(out / f"{name}.png", buf.getvalue())
    return png, atomic_write_json(out / f"{name}.json", rec)


def write_record(name: str, meta: Mapping[str, Any], out: str | Path) -> Path:
    """Rewrite only ``<out>/<name>.json`` (new numbers for a picture that is not redrawn)."""
    return atomic_write_json(Path(out) / f"{name}.json", record(name, meta))


def load(name: str, out: str | Path) -> dict[str, Any] | None:
    """The record figure ``name`` wrote into ``out`` (see :func:`save`), or None if it has none yet.

    This is how a figure uses another's results: e.g. ``load("fig11_positioning_error",
    args.out)["headline"]``.
    """
    path = Path(out) / f"{name}.json"
    if not path.is_file():
        return None
    return json.loads(path.read_text())
