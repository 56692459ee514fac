"""How much memory a map needs, and whether this machine has that much.

One estimate, used both when a preset is validated (so ``cortexsim run`` with
``sheet.shape = [200000, 200000]`` stops at once with one line) and by the
models before they allocate (so the Python API refuses the same map instead of
failing deep inside Taichi or numpy).

The estimate is the peak of what the code allocates, not every temporary: per
unit and input dimension a float32 weight on the compute device, and on the
host the float64 uniform draw of the initial weights and its float32 copy; a
graph adds its edge storage: the TRN's adjacency slots (neighbour index and age,
int32, per slot, and a degree per unit: N (8 S + 4) bytes, on the device and
once more on the host while they are filled), or a dense (N, N) edge-age matrix.
Slots grow (doubling S) only where a unit's degree needs more; the estimate is
the allocation's.
"""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
from pathlib import Path

from .errors import ConfigError

#: Host bytes per unit and dimension at initialisation: the float64 draw, its
#: float32 copy, and the float32 weights (on the host when the arch is the CPU).
HOST_BYTES_PER_WEIGHT = 8 + 4 + 4
#: Device bytes per unit and dimension: the float32 weights.
DEVICE_BYTES_PER_WEIGHT = 4
#: Adjacency slots per unit at allocation (cortexsim.kernels.chl_graph.INITIAL_SLOTS).
GRAPH_SLOTS = 16
#: Bytes per unit of the adjacency slots: neighbour and age (int32 each) per slot, the degree.
GRAPH_BYTES_PER_UNIT = 8 * GRAPH_SLOTS + 4


def host_memory_bytes() -> int | None:
    """Physical RAM, or the container's memory limit where that is smaller; None if unknown."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # not a POSIX system
        total = None
    limit = _cgroup_limit()
    if limit is not None and (total is None or limit < total):
        return limit
    return total


def _cgroup_limit() -> int | None:
    # cgroup v2, then v1; "max" or a huge v1 sentinel means no limit
    for f in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(f).read_text().strip()
        except OSError:
            continue
        if text.isdigit() and int(text) < 2 ** 60:
            return int(text)
    return None


@functools.lru_cache(maxsize=1)
def gpu_memory_bytes() -> int | None:
    """Memory of the first NVIDIA GPU (from ``nvidia-smi``), or None where unknown.

    Other GPUs (Vulkan, Metal) report no size portably, so they are not checked.
    """
    exe = shutil.which("nvidia-smi")
    if exe is None:
        return None
    try:
        out = subprocess.run([exe, "--query-gpu=memory.total", "--format=csv,noheader,nounits"],
                             capture_output=True, text=True, timeout=10, check=True).stdout
        return int(out.split()[0]) * 2 ** 20  # MiB
    except (OSError, subprocess.SubprocessError, ValueError, IndexError):
        return None


def format_bytes(n: float) -> str:
    """``n`` bytes as a short decimal size: ``"800 GB"``, ``"3.2 TB"``."""
    for unit, size in (("PB", 1e15), ("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            v = n / size
            return f"{v:.2g} {unit}" if v < 10 else f"{v:.0f} {unit}"
    return f"{int(n)} B"


def map_bytes(n_units: int, dim: int, n_edges_matrix: int = 0, edge_bytes: int = 4,
              n_graph_units: int = 0) -> tuple[int, int]:
    """(host, device) bytes a map of ``n_units`` x ``dim`` weights needs at its peak.

    ``n_edges_matrix``: side of a dense edge matrix (0: none), ``edge_bytes``
    its entry size; ``n_graph_units``: units of adjacency slots (the TRN's
    default storage; 0: none).
    """
    weights = n_units * dim
    edges = n_edges_matrix * n_edges_matrix * edge_bytes
    slots = n_graph_units * GRAPH_BYTES_PER_UNIT
    return (weights * HOST_BYTES_PER_WEIGHT + edges + 2 * slots,
            weights * DEVICE_BYTES_PER_WEIGHT + edges + slots)


def check_map_memory(field: str, what: str, n_units: int, dim: int, arch: str | None = None,
                     n_edges_matrix: int = 0, edge_bytes: int = 4, n_graph_units: int = 0) -> None:
    """Refuse a map that cannot fit this machine's memory, naming ``field``.

    ``what`` describes the map for the message, e.g. ``"200000 x 200000 units"``;
    ``arch`` is the Taichi backend (``"cuda"``, or ``"auto"`` where an NVIDIA
    GPU would be taken, also checks the GPU's memory).
    """
    host, device = map_bytes(n_units, dim, n_edges_matrix, edge_bytes, n_graph_units)
    have = host_memory_bytes()
    if have is not None and host > have:
        raise ConfigError(field, f"{what} x {dim} dims needs {format_bytes(host)} of memory; "
                                 f"this machine has {format_bytes(have)}")
    if arch in ("cuda", "auto"):
        gpu = gpu_memory_bytes()
        if gpu is not None and device > gpu:
            raise ConfigError(field, f"{what} x {dim} dims needs {format_bytes(device)} of GPU memory; "
                                     f"this GPU has {format_bytes(gpu)}")
