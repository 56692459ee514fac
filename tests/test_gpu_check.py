"""benchmarks/gpu_check.py: its correctness part on lavapipe (Vulkan) at small size, and its size checks."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import gpu_check  # noqa: E402


def test_sizes_that_cannot_fit_are_skipped_with_a_reason():
    assert gpu_check.fits("cpu", 1000, 3) is None
    why = gpu_check.fits("cpu", 10 ** 12, 5)
    assert why is not None and "host memory" in why


@pytest.mark.slow
@pytest.mark.parametrize("arch", ["vulkan", "cpu"])
def test_small_correctness_run_passes(tmp_path, arch):
    from cortexsim import backend

    if not backend.is_available(arch):
        pytest.skip(f"no {arch} device here")
    out = tmp_path / "check.json"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "gpu_check.py"), "--arch", arch, "--small",
                           "--json", str(out)], capture_output=True, text=True, env=env, timeout=1800)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    data = json.loads(out.read_text())
    assert data["arch"] == arch and data["small"] and data["speed"] == []
    assert len(data["correctness"]) == 7 and all(r["ok"] for r in data["correctness"])
    assert "identical" in data["correctness"][0]["detail"]
