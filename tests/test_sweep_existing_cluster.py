"""The sweep engine joining an existing Ray cluster by address (HOST:PORT)."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time

import pytest

from cortexsim.errors import ConfigError
from cortexsim.sweeps import parse_param, run_sweep
from cortexsim.sweeps.table import read_table

from test_sweep_engine import tiny_cfg

# its tests share module-scoped fixtures: one xdist worker runs them all (pyproject addopts)
pytestmark = pytest.mark.xdist_group('sweep_existing_cluster')


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for_port(port: int, timeout: float, proc: subprocess.Popen, log) -> None:
    """Wait until ``port`` listens; if ``ray start`` exits first, fail with Ray's own words."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            log.seek(0)
            pytest.fail(f"`ray start` exited with {proc.returncode} before port {port} listened:\n"
                        + log.read().decode(errors="replace")[-3000:])
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.5)
    log.seek(0)
    raise TimeoutError(f"nothing listens on port {port} after {timeout} s; ray start said:\n"
                       + log.read().decode(errors="replace")[-3000:])


@pytest.fixture(scope="module")
def ray_head(tmp_path_factory):
    """A Ray head node with one CPU and one declared GPU in its own process group (``ray start --block``), so the
    teardown stops this cluster only, never another one on the machine."""
    # the ray CLI of this interpreter's environment, even when that is not on PATH
    ray = shutil.which("ray", path=os.path.dirname(sys.executable)) or shutil.which("ray")
    if ray is None:
        pytest.skip("the ray CLI is not installed")
    gcs, client = _free_port(), _free_port()
    log = open(tmp_path_factory.mktemp("ray") / "ray_start.log", "w+b")
    proc = subprocess.Popen([ray, "start", "--head", "--block", f"--port={gcs}",
                             f"--ray-client-server-port={client}", "--num-cpus=1",
                             "--num-gpus=1",  # declared, not real: Ray schedules by the count
                             "--include-dashboard=false", "--object-store-memory=200000000",
                             "--disable-usage-stats"],
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        _wait_for_port(gcs, 90, proc, log)
        _wait_for_port(client, 90, proc, log)
        yield {"gcs": f"127.0.0.1:{gcs}", "client": f"ray://127.0.0.1:{client}"}
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:  # a graceful stop can take half a minute
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
        log.close()


# The ray:// (Ray Client) address is not in the automated run: on this 2-core machine the
# client server's per-client process failed to start in about half the tries under load
# (a Ray-side race, "Starting Ray client server failed"; cortexsim retries it 3 times).
# Checked by hand: `ray start --head --ray-client-server-port=23001 ...` then
# `run_sweep(..., address="ray://127.0.0.1:23001")` (docs/phase_transition.md).
@pytest.mark.parametrize("kind", ["gcs"])
def test_sweep_runs_on_an_existing_cluster_and_leaves_it_running(ray_head, tmp_path, kind):
    axes = [parse_param("features.z=1:5:2")]
    res = run_sweep(tiny_cfg(), axes, 1, tmp_path / "sweep", address=ray_head[kind], progress=False)
    assert res.ok and res.n_ran == 2
    rows = read_table(res.table)
    assert [r["features.z"] for r in rows] == [1, 5] and all(r["status"] == "complete" for r in rows)
    # the cluster is still there for the next sweep (joining only disconnects)
    with socket.socket() as s:
        assert s.connect_ex(("127.0.0.1", int(ray_head["gcs"].rsplit(":", 1)[1]))) == 0


@pytest.mark.slow  # the Ray client gives up after its 30 s connection timeout
def test_unreachable_address_is_a_clear_error(tmp_path):
    port = _free_port()  # nothing listens here
    with pytest.raises(ConfigError, match="--address"):
        run_sweep(tiny_cfg(), [parse_param("features.z=1:1:1")], 1, tmp_path / "s",
                  address=f"ray://127.0.0.1:{port}", progress=False)


def test_gpu_tasks_ask_ray_for_a_gpu_and_cpu_tasks_do_not(ray_head, tmp_path):
    """arch auto on a cluster with a GPU: each task is scheduled with num_gpus and gets a GPU
    id from Ray (Taichi then picks what the machine has: cpu here); arch cpu: no GPU."""
    axes = [parse_param("features.z=1:5:2")]
    gpu = run_sweep(tiny_cfg(), axes, 1, tmp_path / "gpu", address=ray_head["gcs"], arch="auto", progress=False)
    assert gpu.ok and [str(r["gpu_ids"]) for r in read_table(gpu.table)] == ["0", "0"]
    cpu = run_sweep(tiny_cfg(), axes, 1, tmp_path / "cpu", address=ray_head["gcs"], arch="cpu", progress=False)
    assert cpu.ok and all(r["gpu_ids"] in ("", None) for r in read_table(cpu.table))
    with pytest.raises(ConfigError, match="--arch"):
        run_sweep(tiny_cfg(), axes, 1, tmp_path / "gpu2", address=ray_head["gcs"], arch="cuda",
                  gpus_per_task=2, progress=False)
