"""Fuzz of the preset files — never a traceback, always the field or the file.

For every shipped preset (cortexsim.catalog.list_presets()) every field of
the parsed TOML (each leaf, list item and table) is replaced by each of
fuzz_support.MUTATIONS (a wrong type, NaN, +-inf, negative, zero, 1e300,
10**30, [] and a nested table), every table gets an unknown key, and the file
is also truncated, made non-UTF-8, emptied and replaced by a folder.  Each
case is loaded by the loader of the preset's kind and either loads (and is
then sane: every number finite, in float32/int64 range) or raises
ConfigError with one line naming the mutated field or the file.  Hypothesis
then tries random values in random fields, random bytes and random cuts.

The number of cases is printed at the end of the run (CASES in fuzz_support).
"""

from __future__ import annotations

import tomllib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzz_support import (MUTATIONS, PRESETS, added_key, dotted, field_name, fields, judge, replaced,
                          report_cases, tables, write)

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('fuzz_inputs')

FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def parsed(info) -> dict:
    return tomllib.loads(info.path.read_text(encoding="utf-8"))


report = pytest.fixture(scope="module", autouse=True)(report_cases)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


@pytest.mark.parametrize("info", PRESETS, ids=[p.name for p in PRESETS])
def test_every_field_every_mutation(info, workdir):
    data = parsed(info)
    # not the shipped name: a controller preset beside it would take it for its arm's
    file = workdir / f"fuzzed-{info.name}.toml"
    outcomes = {"loaded": 0, "refused": 0}
    for path in fields(data):
        old = _value_at(data, path)
        for name, mutate in MUTATIONS.items():
            write(file, replaced(data, path, mutate(old)))
            outcomes[judge(info.kind, file, "field x mutation", field_name(path) or dotted(path), name)] += 1
    for path in tables(data):
        write(file, added_key(data, path))
        where = dotted(path + ("bogus_key",))
        assert judge(info.kind, file, "unknown key", where) == "refused", where
    assert outcomes["refused"] > 0, outcomes


def _value_at(data, path):
    for key in path:
        data = data[key]
    return data


@pytest.mark.parametrize("info", PRESETS, ids=[p.name for p in PRESETS])
def test_broken_files(info, workdir):
    raw = info.path.read_bytes()
    file = workdir / f"{info.name}-broken.toml"
    for k in range(1, 9):  # cut at ninths: mid-key, mid-value, mid-table header...
        judge(info.kind, write(file, raw[: len(raw) * k // 9]), "truncated")
    assert judge(info.kind, write(file, raw[:40] + b"\xff\xfe" + raw[40:]), "not UTF-8") == "refused"
    assert "not UTF-8" in _message(info.kind, file)
    judge(info.kind, write(file, b""), "empty")
    folder = workdir / f"{info.name}-folder.toml"
    folder.mkdir(exist_ok=True)
    assert judge(info.kind, folder, "folder") == "refused"
    assert judge(info.kind, workdir / "missing.toml", "missing") == "refused"


def _message(kind, file) -> str:
    from fuzz_support import LOADERS

    from cortexsim.errors import ConfigError

    with pytest.raises(ConfigError) as err:
        LOADERS[kind](file)
    return str(err.value)


# ------------------------------------------------------------------ hypothesis

TOML_VALUES = st.recursive(
    st.booleans() | st.integers() | st.text(max_size=20)
    | st.floats(allow_nan=True, allow_infinity=True),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(min_size=1, max_size=8), inner, max_size=3),
    max_leaves=8,
)
FIELDS = [(info, path) for info in PRESETS for path in fields(parsed(info))]


@FUZZ
@given(st.sampled_from(FIELDS), TOML_VALUES)
def test_random_value_in_a_random_field(workdir, case, value):
    info, path = case
    file = workdir / "random-value.toml"
    write(file, replaced(parsed(info), path, value))
    judge(info.kind, file, "hypothesis value", field_name(path) or dotted(path))


@FUZZ
@given(st.sampled_from(PRESETS), st.binary(max_size=400))
def test_random_bytes(workdir, info, raw):
    judge(info.kind, write(workdir / "random-bytes.toml", raw), "hypothesis bytes")


@FUZZ
@given(st.sampled_from(PRESETS), st.floats(0, 1), st.binary(max_size=8))
def test_random_cut_and_splice(workdir, info, where, junk):
    raw = info.path.read_bytes()
    k = int(where * len(raw))
    judge(info.kind, write(workdir / "spliced.toml", raw[:k] + junk), "hypothesis splice")
