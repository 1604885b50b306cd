"""Cells on a Dask distributed cluster (`bodyschema run ID --scheduler ADDRESS`, or
`--scheduler local` for a LocalCluster here).

Cells are pure functions of their `Cell`, so the scheduler may run them anywhere and in any
order, and run a cell again when the worker holding it dies: the table is the same whatever the
backend and the number of workers. Each cell is one task with one BLAS thread (workers should
have one thread each: `dask worker ADDRESS --nthreads 1`); a task whose worker dies is
rescheduled by Dask (up to its `distributed.scheduler.allowed-failures`, 3 by default) and only
then reported as `crashed`. Time and memory limits are the cluster's own here (the workers'
--memory-limit; the nanny restarts a worker past it).
"""
from __future__ import annotations

import re

from .cache import cell_key
from .protocol import UsageError
from .worker import failed, run_cell


ADDRESS = re.compile(r"^(?:(tcp|tls|ucx|ws|wss|inproc)://)?(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.-]+)"
                     r":(\d{1,5})/?$")
CONNECT_TIMEOUT_S = 5.0
FORMS = "'local' (a LocalCluster here) or a scheduler address PROTOCOL://HOST:PORT " \
        "(tcp://host:8786, tls://...) or HOST:PORT"


def check_scheduler(scheduler) -> None:
    """Refuse (UsageError naming the valid forms) a --scheduler that is not 'local' or an
    address."""
    if scheduler == "local" or not isinstance(scheduler, str):
        return
    m = ADDRESS.match(scheduler.strip())
    if not m or not 0 < int(m.group(3)) < 65536:
        raise UsageError(f"--scheduler {scheduler!r}: not a scheduler; give {FORMS}")


def client_for(scheduler, jobs: int):
    """A distributed.Client: `scheduler` is a Client already, "local" (a LocalCluster of `jobs`
    single-threaded worker processes) or a scheduler address such as tcp://host:8786."""
    from distributed import Client, LocalCluster

    if isinstance(scheduler, Client):
        return scheduler, False
    if scheduler == "local":
        from .pool import safe_path

        with safe_path():   # its worker processes: the current folder not first on their path
            cluster = LocalCluster(n_workers=max(1, jobs), threads_per_worker=1, processes=True,
                                   dashboard_address=None)
        return Client(cluster), True
    check_scheduler(scheduler)
    try:
        return Client(scheduler.strip(), timeout=CONNECT_TIMEOUT_S), True
    except (OSError, TimeoutError, ValueError) as exc:
        raise UsageError(f"--scheduler {scheduler}: no Dask scheduler answered within "
                         f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}: {exc}); start one "
                         f"(`dask scheduler`) or give {FORMS}") from None


def close(client) -> None:
    """Close a client that `client_for` made, and its LocalCluster."""
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def run(cells, scheduler, on_result, jobs: int = 2, on_start=None) -> None:
    """Submit `cells`, in order, as one task each; `on_start(cell)` is called as a cell is
    submitted (the scheduler, not this process, decides when it starts), and
    `on_result(cell, (index, rows, artifacts))` for each cell as it ends, as with suite.pool."""
    from distributed import as_completed

    client, own = client_for(scheduler, jobs)
    try:
        # one task per cell given, even for two equal cells (one stream may hold a cell twice,
        # under two protocols' limits)
        by_key = {f"cell-{cell_key(c)}-{i}": c for i, c in enumerate(cells)}
        futures = []
        for key, cell in by_key.items():
            futures.append(client.submit(run_cell, cell, key=key, pure=False))
            if on_start is not None:
                on_start(cell)
        for fut in as_completed(futures):
            cell = by_key[fut.key]
            try:
                result = fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker and friends: the cell's loss
                result = failed(cell, "crashed", f"on the cluster: {type(exc).__name__}: {exc}")
            on_result(cell, result)
    except KeyboardInterrupt:
        client.cancel(futures)
        raise
    finally:
        if own:
            close(client)
