"""What a wheel must carry, and the built-in presets by name.

.ci/run installs the built wheel into a new environment and uses it from
another folder; these tests keep the package list and the package data in
pyproject.toml from falling behind the source tree.
"""

from __future__ import annotations

import fnmatch
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

import cortexsim
from cortexsim.catalog import SCENES_DIR, builtin_path, list_presets
from cortexsim.cli import main
from cortexsim.config import load_toml
from cortexsim.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
SETUPTOOLS = PYPROJECT["tool"]["setuptools"]


def _source_packages() -> set[str]:
    out = set()
    for top, name in (("cortexsim", "cortexsim"), ("robot", "cortexsim.robot"), ("scenes", "cortexsim.scenes")):
        for init in (ROOT / top).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / top).parts
            out.add(".".join((name, *rel)))
    # the scenes' sub-folders hold data only (MJCF includes) and are shipped as packages too
    for folder in (ROOT / "scenes").rglob("*"):
        if folder.is_dir() and folder.name != "__pycache__":
            out.add(".".join(("cortexsim.scenes", *folder.relative_to(ROOT / "scenes").parts)))
    return out


def test_pyproject_lists_every_package_of_the_tree():
    assert set(SETUPTOOLS["packages"]) == _source_packages()


def test_package_data_covers_every_preset_and_scene_file():
    package_data = SETUPTOOLS["package-data"]
    data = [p.relative_to(SCENES_DIR) for p in SCENES_DIR.rglob("*") if p.is_file() and p.suffix in (".toml", ".xml")]
    assert data, "no presets found"
    missing = []
    for d in data:
        package = ".".join(("cortexsim.scenes", *d.parent.parts))
        if not any(fnmatch.fnmatch(d.name, pat) for pat in package_data.get(package, [])):
            missing.append(d.as_posix())
    assert missing == []


def test_the_version_is_defined_once(capsys):
    assert metadata.version("cortexsim") == cortexsim.__version__
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"cortexsim {cortexsim.__version__}"


def test_presets_lists_every_builtin_with_a_summary(capsys):
    assert main(["presets"]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = sorted(p.stem for p in SCENES_DIR.glob("*.toml"))
    assert [ln.split()[0] for ln in lines] == names
    for info in list_presets():
        assert 10 < len(info.description) <= 100, info.name


def test_a_builtin_preset_loads_by_name_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    by_name = load_toml("v1_orientation_ocularity")
    assert by_name == load_toml(SCENES_DIR / "v1_orientation_ocularity.toml")
    assert load_toml("v1_orientation_ocularity.toml") == by_name
    assert builtin_path("../scenes/softarm") is None


def test_a_local_file_wins_over_a_builtin_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "softarm.toml").write_text('[experiment]\nname = "mine"\n')
    assert load_toml("softarm.toml") == {"experiment": {"name": "mine"}}


def test_an_unknown_name_lists_the_builtins(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match="not a built-in preset.*v1_orientation_ocularity"):
        load_toml("no_such_preset")


def test_the_old_top_level_robot_import_says_what_to_write():
    res = subprocess.run([sys.executable, "-c", "import robot"], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode != 0
    assert "cortexsim.robot" in res.stderr.splitlines()[-1]
