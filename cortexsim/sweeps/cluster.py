"""Starting, joining and leaving a Ray cluster for a sweep.

``address=None`` starts a private local cluster (``address="local"``, never an
existing one found on this machine) and shuts it down afterwards;
``"auto"`` or ``"ray://host:port"`` joins an existing cluster and only
disconnects.  The local cluster is small on purpose: no dashboard and a 200 MB
object store, so that it starts in seconds on a laptop or a CI runner (the
tasks pass only configs and rows, never arrays).
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from typing import Iterator

from ..errors import ConfigError

LOCAL_OBJECT_STORE_BYTES = 200 * 1024 ** 2
CLIENT_ATTEMPTS = 3  # connection attempts to a ray:// (Ray Client) address


def _check_address(address: str | None) -> None:
    if address is None or address == "auto" or address.startswith("ray://") or ":" in address:
        return
    raise ConfigError("--address", f"{address!r} is not a Ray address; allowed: auto, ray://HOST:PORT or HOST:PORT "
                      "(or leave it out to start a local cluster)")


@contextmanager
def ray_cluster(address: str | None = None, num_cpus: int | None = None,
                num_gpus: int | None = None) -> Iterator[dict[str, float]]:
    """Connect to (or start) a Ray cluster; yields its total resources."""
    _check_address(address)
    import ray

    if address is None:
        ray.init(address="local", num_cpus=num_cpus or os.cpu_count() or 1, num_gpus=num_gpus,
                 include_dashboard=False, object_store_memory=LOCAL_OBJECT_STORE_BYTES,
                 log_to_driver=False, configure_logging=True, logging_level="ERROR")
    else:
        # The Ray Client server starts one process per client and that start fails now
        # and then on a busy machine ("Starting Ray client server failed"): try again
        # before giving up.  A plain HOST:PORT address connects once.
        attempts = CLIENT_ATTEMPTS if address.startswith("ray://") else 1
        for attempt in range(1, attempts + 1):
            try:
                ray.init(address=address, log_to_driver=False, logging_level="ERROR")
                break
            except ConnectionError as exc:
                if attempt == attempts or "client server failed" not in str(exc):
                    raise ConfigError("--address", f"cannot connect to Ray at {address!r}: {exc}") from None
                ray.shutdown()
                time.sleep(2.0)
    try:
        yield dict(ray.cluster_resources())
    finally:
        ray.shutdown()
