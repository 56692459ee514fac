"""Shared fixtures.

``arch``: kernel tests run once per Taichi backend available here among
``cpu`` and ``vulkan`` (Mesa's lavapipe gives a Vulkan device on any machine,
so the GPU code path is tested without a GPU).  Restrict with
``CORTEXSIM_TEST_ARCHS=cpu`` (comma-separated).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # for tests/reference.py

if os.environ.get("PYTEST_XDIST_WORKER") and "TI_OFFLINE_CACHE_FILE_PATH" not in os.environ:
    # One Taichi offline cache per xdist worker: two workers compiling the same kernel into one
    # cache is the suspect of a Vulkan launch that once failed in CI with "argument not found"
    # (not reproduced; each worker then compiles its own kernels once).
    # A new worker cache starts as a copy of the shared one, so that kernels compiled before
    # (by a run in one process, or by an earlier version) are not compiled again.
    import shutil

    import taichi as ti

    shared_cache = ti.lang.impl.default_cfg().offline_cache_file_path
    worker_cache = os.path.join(shared_cache, f"xdist-{os.environ['PYTEST_XDIST_WORKER']}")
    if not os.path.isdir(worker_cache) and os.path.isdir(shared_cache):
        shutil.copytree(shared_cache, worker_cache, ignore=shutil.ignore_patterns("xdist-*"))
    os.environ["TI_OFFLINE_CACHE_FILE_PATH"] = worker_cache


def _test_archs() -> list[str]:
    from cortexsim import backend

    wanted = os.environ.get("CORTEXSIM_TEST_ARCHS", "cpu,vulkan").split(",")
    have = backend.available_archs()
    return [a for a in wanted if a in have]


TEST_ARCHS = _test_archs()
if "vulkan" not in TEST_ARCHS:  # say so, never skip silently
    print("note: no Vulkan device here; GPU-path kernel tests run on cpu only "
          "(install mesa-vulkan-drivers libvulkan1 for lavapipe)", file=sys.stderr)


def pytest_xdist_auto_num_workers(config) -> int:
    """``-n auto`` (pyproject addopts): one worker a core this process may use, at most four.

    Most of a test's time is Taichi compiling on one thread, so a worker a core pays; beyond
    four, the workers' own Taichi thread pools and their compilations contend for memory.
    """
    return max(1, min(4, len(os.sched_getaffinity(0))))


@pytest.fixture(params=TEST_ARCHS)
def arch(request) -> str:
    """Initialise Taichi on each test arch in turn (re-initialising when it changes)."""
    from cortexsim import backend

    return backend.init(request.param)


@pytest.fixture
def cpu() -> str:
    from cortexsim import backend

    return backend.init("cpu")
