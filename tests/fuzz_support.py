"""Helpers of the input fuzz (tests/test_fuzz_inputs.py, tests/test_fuzz_cli.py).

A *field* of a parsed preset is a path of keys and list indices, e.g.
``("sheet", "shape", 0)``, written ``sheet.shape[0]``.  Every case writes a
file, loads it with the loader of the preset's kind and judges the outcome
with :func:`judge`; :data:`CASES` counts what was tried, by family.
"""

from __future__ import annotations

import copy
import math
from collections import Counter
from pathlib import Path
from typing import Any, Callable, Iterator

import tomli_w

from cortexsim import presets
from cortexsim.catalog import list_presets
from cortexsim.config import FLOAT_LIMIT, INT_LIMIT
from cortexsim.errors import ConfigError
from cortexsim.robot import scene
from cortexsim.robot.controllers import settings

FieldPath = tuple[Any, ...]

#: Cases tried so far, by family (printed at the end of the session, for the closing note).
CASES: Counter = Counter()

LOADERS: dict[str, Callable[[Path], dict]] = {
    "cortical map": presets.load_preset,
    "sweep": presets.load_preset,
    "SoftArm": scene.load_preset,
    "robot controller": settings.load_settings,
}

PRESETS = list_presets()


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


#: Replacements of one field's value (the old value is given, for "wrong type" and "negative").
MUTATIONS: dict[str, Callable[[Any], Any]] = {
    "wrong type": lambda v: 12345 if isinstance(v, str) else "wrong type",
    "nan": lambda v: math.nan,
    "+inf": lambda v: math.inf,
    "-inf": lambda v: -math.inf,
    "negative": lambda v: -abs(v) - 1 if _is_number(v) else -1,
    "zero": lambda v: 0,
    "huge float": lambda v: 1e300,
    "huge int": lambda v: 10 ** 30,
    "empty list": lambda v: [],
    "nested table": lambda v: {"nested": {"x": 1}},
}
#: Mutations that no field may accept: a preset that loads with one of them is a bug.
NEVER_LOADS = {"wrong type", "nan", "+inf", "-inf", "huge float", "empty list", "nested table"}


def fields(node: Any, path: FieldPath = ()) -> Iterator[FieldPath]:
    """Every leaf, list item and table below ``node`` (not ``node`` itself)."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        yield path + (key,)
        yield from fields(value, path + (key,))


def tables(node: Any, path: FieldPath = ()) -> Iterator[FieldPath]:
    """Every table, the document itself included."""
    if isinstance(node, dict):
        yield path
        for key, value in node.items():
            yield from tables(value, path + (key,))


def dotted(path: FieldPath) -> str:
    out = ""
    for key in path:
        out += f"[{key}]" if isinstance(key, int) else (f".{key}" if out else str(key))
    return out


def field_name(path: FieldPath) -> str:
    """The dotted name of the field a path is in: its list indices dropped."""
    keys = []
    for key in path:
        if isinstance(key, int):
            break
        keys.append(key)
    return ".".join(keys)


def replaced(data: dict, path: FieldPath, value: Any) -> dict:
    """A deep copy of ``data`` with the value at ``path`` replaced."""
    out = copy.deepcopy(data)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


def added_key(data: dict, path: FieldPath) -> dict:
    """A deep copy of ``data`` with an unknown key in the table at ``path``."""
    out = copy.deepcopy(data)
    node = out
    for key in path:
        node = node[key]
    node["bogus_key"] = 1
    return out


def write(file: Path, data: dict | bytes) -> Path:
    file.write_bytes(data if isinstance(data, bytes) else tomli_w.dumps(data).encode())
    return file


def assert_sane(node: Any, where: str = "") -> None:
    """Every number that loaded is finite and fits the float32 / int64 the code computes in."""
    if isinstance(node, dict):
        for key, value in node.items():
            assert_sane(value, f"{where}.{key}")
    elif isinstance(node, (list, tuple)):
        for i, value in enumerate(node):
            assert_sane(value, f"{where}[{i}]")
    elif isinstance(node, float):
        assert math.isfinite(node) and abs(node) <= FLOAT_LIMIT, f"{where} loaded as {node!r}"
    elif isinstance(node, int) and not isinstance(node, bool):
        assert -INT_LIMIT <= node < INT_LIMIT, f"{where} loaded as {node!r}"


def judge(kind: str, file: Path, family: str, mutated: str | None = None,
          mutation: str | None = None) -> str:
    """Load ``file``; "loaded" (then sane) or "refused" (one line naming the field or the file).

    ``mutated``: the dotted field that was changed, None for whole-file cases,
    whose message must name the file or some field.  Any other exception fails
    the test with its traceback.
    """
    CASES[family] += 1
    try:
        cfg = LOADERS[kind](file)
    except ConfigError as err:
        msg = str(err)
        assert "\n" not in msg, f"{family}: a message of several lines: {msg!r}"
        if mutated is not None:
            assert mutated in msg or str(file) in msg, f"{family} of {mutated}: the message names neither: {msg}"
        else:
            assert err.field, f"{family}: no field or file named: {msg}"
        return "refused"
    assert mutation not in NEVER_LOADS, f"{mutated} = {mutation} was accepted"
    assert_sane(cfg)
    return "loaded"


def report_cases(request) -> Iterator[None]:
    """Module fixture body: after the module, print how many cases ran so far (the closing note quotes it)."""
    yield
    detail = ", ".join(f"{k} {v}" for k, v in sorted(CASES.items()))
    with request.config.pluginmanager.get_plugin("capturemanager").global_and_fixture_disabled():
        print(f"\nfuzz cases so far: {sum(CASES.values())} ({detail})")
