"""Cells on a Dask distributed cluster (`bodyschema run ID --scheduler ADDRESS`, or
`--scheduler local` for a LocalCluster here).

Cells are pure functions of their `Cell`, so the scheduler may run them anywhere and in any
order, and run a cell again when the worker holding it dies: the table is the same whatever the
backend and the number of workers. Each cell is one task with one BLAS thread (workers should
have one thread each: `dask worker ADDRESS --nthreads 1`); a task whose worker dies is
rescheduled by Dask (up to its `distributed.scheduler.allowed-failures`, 3 by default) and only
then reported as `crashed`. Each cell runs under the same time and memory limits as on the
embedded pool (`--cell-timeout`, `--cell-memory`): in a process of its own started by the Dask
worker (`run_limited`, suite.pool's isolated workers), so a hanging or memory-hungry cell costs
its own status (`timeout`, `out-of-memory`) and never keeps a Dask worker busy; the workers'
--memory-limit still applies to the worker as a whole.
"""
from __future__ import annotations

import re
import threading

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
    _reachable(scheduler.strip())
    try:
        return Client(scheduler.strip(), timeout=CONNECT_TIMEOUT_S), True
    except (OSError, TimeoutError) as exc:
        raise UsageError(f"--scheduler {scheduler}: no Dask scheduler answered within "
                         f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}: {exc}); start one "
                         f"(`dask scheduler`) or give {FORMS}") from None
    except Exception as exc:  # noqa: BLE001 - something else listens there
        raise UsageError(f"--scheduler {scheduler}: what answers there is not a Dask scheduler "
                         f"(its handshake failed: {type(exc).__name__}: {str(exc)[:200]}); "
                         f"give {FORMS}") from None


def _reachable(address: str) -> None:
    """Refuse at once a TCP address where nothing listens (Dask itself retries until its
    timeout): a plain connection, within CONNECT_TIMEOUT_S."""
    import socket

    m = ADDRESS.match(address)
    if not m or (m.group(1) or "tcp") not in ("tcp", "tls"):
        return
    host = m.group(2).strip("[]")
    try:
        socket.create_connection((host, int(m.group(3))), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise UsageError(f"--scheduler {address}: no Dask scheduler answered "
                         f"({exc.strerror or type(exc).__name__}); start one (`dask scheduler`) "
                         f"or give {FORMS}") from None


def close(client) -> None:
    """Close a client that `client_for` made, and its LocalCluster."""
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


_ONE_AT_A_TIME = threading.Lock()


def run_limited(cell, timeout_s, memory_gb):
    """A cell under its time and memory limits on a Dask worker: in a process of its own, as
    on the embedded pool (suite.pool: the cell workers are this worker's children, kept
    between tasks, killed with their process group on a timeout). One at a time per worker
    process (workers should have one thread each)."""
    import multiprocessing

    from . import pool

    out = []
    with _ONE_AT_A_TIME:
        # a Dask worker process may be daemonic, which multiprocessing takes to mean "has no
        # children"; the cell workers are daemonic themselves and die with it
        config = multiprocessing.current_process()._config
        daemon = config.get("daemon")
        config["daemon"] = False
        try:
            pool.run([cell], 1, lambda c, result: out.append(result),
                     lambda c: (timeout_s, memory_gb))
        finally:
            if daemon is None:
                config.pop("daemon", None)
            else:
                config["daemon"] = daemon
    return out[0]


def run(cells, scheduler, on_result, jobs: int = 2, on_start=None, limits=None) -> None:
    """Submit `cells`, in order, as one task each; `on_start(cell)` is called as a cell is
    submitted (the scheduler, not this process, decides when it starts), and
    `on_result(cell, (index, rows, artifacts))` for each cell as it ends, as with suite.pool.
    `limits(cell)`: the cell's (timeout_s, memory_gb), which it runs under on its worker
    (`run_limited`); None: in the worker's own process, under the cluster's limits only."""
    from distributed import as_completed

    client, own = client_for(scheduler, jobs)
    try:
        # one task per cell given, even for two equal cells (one stream may hold a cell twice,
        # under two protocols' limits)
        by_key = {f"cell-{cell_key(c)}-{i}": c for i, c in enumerate(cells)}
        futures = []
        for key, cell in by_key.items():
            if limits is None:
                futures.append(client.submit(run_cell, cell, key=key, pure=False))
            else:
                futures.append(client.submit(run_limited, cell, *limits(cell), key=key,
                                             pure=False))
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
