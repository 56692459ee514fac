"""The built-in presets: TOML files shipped with the package (``cortexsim.scenes``).

In a checkout they are the files of the top-level ``scenes/`` folder; in an
installed wheel the same files sit inside the package, so ``cortexsim run
v1_orientation_ocularity`` works from any folder.  A preset is named by its
file name without ``.toml``; its one-line description is the first line of
the comment that opens the file (tests/test_catalog.py keeps them filled).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import cortexsim.scenes as _scenes_package

#: Folder of the built-in presets and MJCF scenes.
SCENES_DIR: Path = Path(_scenes_package.__file__).resolve().parent


@dataclass(frozen=True)
class PresetInfo:
    """One built-in preset: its name, what it configures, and its first comment line."""

    name: str
    kind: str
    description: str
    path: Path


def builtin_path(name: str) -> Path | None:
    """The file of the built-in preset ``name`` (with or without ``.toml``), or None."""
    stem = name[:-5] if name.endswith(".toml") else name
    if not stem or "/" in stem or "\\" in stem or stem.startswith("."):
        return None
    p = SCENES_DIR / f"{stem}.toml"
    return p if p.is_file() else None


def preset_kind(data: dict) -> str:
    """What a parsed preset configures, from its sections."""
    if "controller" in data:
        return "robot controller"
    if "scene" in data:
        return "SoftArm"
    if "sweep" in data:
        return "sweep"
    return "cortical map"


def summary_line(text: str) -> str:
    """The first line of the comment that opens a TOML file: the preset's one-line summary."""
    first = text.splitlines()[0] if text else ""
    return first.lstrip("#").strip() if first.startswith("#") else ""


def list_presets() -> list[PresetInfo]:
    """Every built-in preset, sorted by name."""
    out = []
    for p in sorted(SCENES_DIR.glob("*.toml")):
        text = p.read_text(encoding="utf-8")
        out.append(PresetInfo(p.stem, preset_kind(tomllib.loads(text)), summary_line(text), p))
    return out


def builtin_names() -> list[str]:
    """The names of the built-in presets."""
    return [p.stem for p in sorted(SCENES_DIR.glob("*.toml"))]
