"""Run one benchmark measurement in a fresh Python process (shared by the benchmark scripts).

Each implementation is timed in its own process so that its compile caches, thread
pools and peak memory do not leak into the next one's numbers.  The worker is the
calling script itself, run as ``script --worker IMPL H W STEPS``; it prints one JSON
line last.
"""

from __future__ import annotations

import json
import subprocess
import sys


def run_worker(script: str, impl: str, h: int, w: int, steps: int, timeout: float) -> dict:
    """The worker's JSON result, or ``{"impl": impl, "error": why}`` if it failed or timed out."""
    cmd = [sys.executable, script, "--worker", impl, str(h), str(w), str(steps)]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"impl": impl, "error": f"timed out after {timeout:.0f} s"}
    if r.returncode != 0:
        return {"impl": impl, "error": (r.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(r.stdout.strip().splitlines()[-1])
