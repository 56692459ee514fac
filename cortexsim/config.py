"""Declarative validation of TOML presets.

A preset is a nested table.  Each section is described by a *schema*: a dict
mapping key -> :class:`Field` (or -> another schema dict for a sub-table).
:func:`validate` checks a parsed TOML dict against it and returns a new dict
with defaults filled in.  Every problem is reported as one
:class:`~cortexsim.errors.ConfigError` naming the dotted field and what is
allowed, so that a user never sees a traceback from deep inside a model.

The robot presets use the same machinery; keeping one validator means one set
of messages and one place to fix them.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .errors import ConfigError

#: TOML's bare keys (A-Z a-z 0-9 _ -); any other key is shown quoted in error messages.
BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")

_MISSING = object()

#: Largest number a float field takes: the maps compute in float32, where a
#: larger value becomes inf.
FLOAT_LIMIT = 3.4028234663852886e38
#: Integers are 64-bit, as TOML specifies (Python's parser takes any size, numpy does not).
INT_LIMIT = 2 ** 63

Schema = Mapping[str, "Field | Schema"]


@dataclass(frozen=True)
class Field:
    """One preset key.

    Parameters
    ----------
    kind:
        ``float``, ``int``, ``str``, ``bool``, ``list`` or a tuple of these.
        ``int`` values are accepted where ``float`` is asked for.
    default:
        Value used when the key is absent; leave unset for a required key.
    check:
        Optional predicate on the (type-checked) value; ``describe`` says what
        it requires, e.g. ``"> 0"``.
    choices:
        Allowed values for a string (or other) key.
    doc:
        One line for the documentation.
    """

    kind: type | tuple[type, ...]
    default: Any = _MISSING
    check: Callable[[Any], bool] | None = None
    describe: str = ""
    choices: Sequence[Any] | None = None
    doc: str = ""
    item_kind: type | None = None
    length: int | tuple[int, int] | None = None

    @property
    def required(self) -> bool:
        return self.default is _MISSING


def _type_name(kind: type | tuple[type, ...]) -> str:
    if isinstance(kind, tuple):
        return " or ".join(_type_name(k) for k in kind)
    return {float: "a number", int: "an integer", str: "a string", bool: "true/false",
            list: "a list", dict: "a table"}.get(kind, kind.__name__)


def _coerce(path: str, value: Any, spec: Field) -> Any:
    kinds = spec.kind if isinstance(spec.kind, tuple) else (spec.kind,)
    # bool is a subclass of int in Python; a TOML `true` is never a number here.
    if isinstance(value, bool) and bool not in kinds:
        raise ConfigError(path, f"must be {_type_name(spec.kind)}, got {value!r}")
    ok = False
    for k in kinds:
        if k is float and isinstance(value, (int, float)):
            try:
                value = float(value)
            except OverflowError:  # an integer beyond any float
                raise ConfigError(path, f"must be a finite number, got {value!r}") from None
            ok = True
            break
        if k is int and isinstance(value, int):
            ok = True
            break
        if isinstance(value, k):
            ok = True
            break
    if not ok:
        raise ConfigError(path, f"must be {_type_name(spec.kind)}, got {value!r}")
    if isinstance(value, float) and not (math.isfinite(value) and abs(value) <= FLOAT_LIMIT):
        raise ConfigError(path, f"must be a finite number (at most {FLOAT_LIMIT:.2g} in size), got {value!r}")
    if isinstance(value, int) and not isinstance(value, bool) and not -INT_LIMIT <= value < INT_LIMIT:
        raise ConfigError(path, f"must be a 64-bit integer, got {value!r}")
    if isinstance(value, list):
        if spec.length is not None:
            lo, hi = (spec.length, spec.length) if isinstance(spec.length, int) else spec.length
            if not lo <= len(value) <= hi:
                want = str(lo) if lo == hi else f"{lo} to {hi}"
                raise ConfigError(path, f"must have {want} entries, got {len(value)}")
        if spec.item_kind is not None:
            item_spec = Field(spec.item_kind)
            value = [_coerce(f"{path}[{i}]", v, item_spec) for i, v in enumerate(value)]
    if spec.choices is not None and value not in spec.choices:
        allowed = ", ".join(repr(c) for c in spec.choices)
        raise ConfigError(path, f"must be one of {allowed}, got {value!r}")
    if spec.check is not None and not spec.check(value):
        raise ConfigError(path, f"must be {spec.describe}, got {value!r}")
    return value


def validate(data: Mapping[str, Any], schema: Schema, path: str = "") -> dict[str, Any]:
    """Check ``data`` against ``schema``; return it with defaults filled in.

    Unknown keys are refused (a typo must not silently fall back to a default).
    """
    if not isinstance(data, Mapping):
        raise ConfigError(path or "<preset>", f"must be a table, got {data!r}")
    out: dict[str, Any] = {}
    for key in data:
        if key not in schema:
            allowed = ", ".join(sorted(schema))
            raise ConfigError(_join(path, key), f"unknown key; allowed here: {allowed}")
    for key, spec in schema.items():
        sub = _join(path, key)
        if isinstance(spec, Mapping):
            out[key] = validate(data.get(key, {}), spec, sub)
            continue
        if key in data:
            out[key] = _coerce(sub, data[key], spec)
        elif spec.required:
            raise ConfigError(sub, f"is required ({_type_name(spec.kind)}{', ' + spec.doc if spec.doc else ''})")
        else:
            out[key] = spec.default
    return out


def _join(path: str, key: str) -> str:
    # A key that is not a bare TOML key (a newline, a dot, a space...) is quoted as TOML would
    # write it, so that the field's name stays one line and says which key it was.
    if not BARE_KEY.fullmatch(key):
        key = json.dumps(key)
    return f"{path}.{key}" if path else key


def resolve_preset(path: str | Path) -> Path:
    """The preset file that ``path`` names: an existing file, or a built-in preset's name."""
    from .catalog import builtin_names, builtin_path

    p = Path(path)
    if not p.exists() and builtin_path(str(path)) is not None:
        p = builtin_path(str(path))
    if p.is_dir():
        raise ConfigError(str(p), "is a folder, not a preset file")
    if not p.is_file():
        raise ConfigError(str(p), "preset file not found, and not a built-in preset "
                                  f"(built-in: {', '.join(builtin_names())})")
    return p


def load_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML preset, turning every way it can be unreadable into one clear message.

    ``path`` is a file, or the name of a built-in preset (``cortexsim presets``
    lists them) such as ``"v1_orientation_ocularity"``.
    """
    p = resolve_preset(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ConfigError(str(p), f"cannot be read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(str(p), f"is not UTF-8 text (byte {exc.start}): a preset is a TOML file") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(p), f"is not valid TOML: {exc}") from None


def positive(x: float) -> bool:
    return x > 0


def file_name(s: str) -> bool:
    """A usable file name: not blank, no NUL byte (which no OS path may hold)."""
    return bool(s.strip()) and "\0" not in s


def non_negative(x: float) -> bool:
    return x >= 0


def in_unit_interval(x: float) -> bool:
    return 0 < x <= 1


def set_path(data: dict[str, Any], dotted: str, value: Any) -> None:
    """Set ``data["a"]["b"] = value`` for ``dotted == "a.b"`` (for CLI overrides and sweeps)."""
    keys = dotted.split(".")
    node = data
    for k in keys[:-1]:
        node = node.setdefault(k, {})
        if not isinstance(node, dict):
            raise ConfigError(dotted, f"{k!r} is not a table")
    node[keys[-1]] = value
