"""Backend selection: names, the environment variable, clear errors."""

from __future__ import annotations

import subprocess
import sys

import pytest

from cortexsim import backend
from cortexsim.errors import BackendError


def test_unknown_arch_names_the_allowed_ones():
    with pytest.raises(BackendError, match="allowed: auto, cpu, cuda, vulkan, metal"):
        backend.requested_arch("tpu")


def test_environment_variable_is_read(monkeypatch):
    monkeypatch.setenv("CORTEXSIM_ARCH", "CPU")
    assert backend.requested_arch() == "cpu"
    assert backend.requested_arch("vulkan") == "vulkan"  # an explicit argument wins


def test_cpu_init_reports_cpu(cpu):
    assert backend.current_arch() == "cpu"
    assert backend.init("auto") == "cpu"  # already initialised: auto keeps it


@pytest.mark.skipif("cuda" in backend.available_archs(), reason="a CUDA device is present")
def test_missing_arch_is_a_clear_error_not_a_silent_fallback():
    # in a fresh process, so the test session's Taichi is untouched
    code = ("from cortexsim import backend\n"
            "try:\n    backend.init('cuda')\nexcept backend.BackendError as e:\n    print('ERR', e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "ERR arch: the 'cuda' backend is not available" in r.stdout, r.stdout + r.stderr
    assert "Traceback" not in r.stderr


def test_auto_never_picks_software_vulkan_without_a_gpu(monkeypatch):
    monkeypatch.setattr(backend, "_has_gpu_device", lambda: False)
    monkeypatch.setattr(backend, "is_available", lambda a: a in ("vulkan", "cpu"))
    assert backend.auto_arch() == "cpu"
    monkeypatch.setattr(backend, "_has_gpu_device", lambda: True)
    assert backend.auto_arch() == "vulkan"


def test_stdout_stays_clean_for_machine_readable_output():
    """Neither Taichi's import banner nor its init message reaches stdout."""
    code = ("import cortexsim\nfrom cortexsim import backend\nbackend.init('cpu')\n"
            "import json\nprint(json.dumps({'ok': True}))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    import json

    assert json.loads(r.stdout) == {"ok": True}
