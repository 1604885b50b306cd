"""Isolated cells: each cell runs in a worker process of its own pool, under a time and a
memory limit, so that no cell can take the sweep down with it.

A worker is a long-lived process that runs one cell at a time (started once: importing numpy,
MuJoCo and scikit-learn costs about a second). It is a fresh interpreter (`python -c`, `_Process`)
that takes the parent's import path and folder and never imports the parent's `__main__`: a
multiprocessing "spawn" child would, so a user's script calling the suite without an
`if __name__ == "__main__":` guard would run again in every worker (and fail there). The parent
waits on every worker's pipe and process sentinel at once:
- a result arrives: the cell is done (its own status: ok, error, invalid, skipped);
- the cell runs past its time limit: the worker is killed and replaced, the cell is `timeout`;
- the worker dies (a plug-in calling os._exit, a segfault, the kernel's OOM killer): the cell
  is `crashed`, with the exit code or signal, and the worker is replaced;
- the cell allocates past its memory limit (RLIMIT_AS, set in the worker for each cell): the
  MemoryError becomes `out-of-memory`.
Ctrl-C stops the pool at once (workers are killed), keeping what has finished.
"""
from __future__ import annotations

import atexit
import contextlib
import json
import os
import resource
import signal
import socket
import subprocess
import sys
import time
import traceback
from collections import deque
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait

from .protocol import TIMING
from .worker import failed, run_cell


def _limit_memory(gb: float | None) -> None:
    soft = resource.RLIM_INFINITY if not gb else int(gb * 2**30)
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY and (soft == resource.RLIM_INFINITY or soft > hard):
        soft = hard
    resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


STARTED = "started"   # a worker's word that it has a cell: its time limit runs from here
START_LIMIT_S = 300.0  # a worker that takes longer to start and take its cell has crashed


def _warm_up(cell) -> None:
    """Import the modules of the cell's data function and learner: the worker's start-up, not
    the cell's time (its failures are the cell's, raised again when it runs)."""
    import importlib

    import learners

    with contextlib.suppress(Exception):
        importlib.import_module(cell.data.partition(":")[0])
    with contextlib.suppress(Exception):
        learners.resolve(learners.parse_spec(cell.learner).name)


LOG_LIMIT = 1 << 20   # a cell's output kept on disk (bytes; beyond, it starts over: checked
#                       every 50 ms, so the file stays within what the cell writes in that time)
LOG_TAIL = 4096       # the last bytes of a cell's output shown on the terminal


class _Output:
    """The worker's stdout and stderr (file descriptors 1 and 2, so C libraries and child
    processes too) go to its log file, kept under LOG_LIMIT bytes by a watchdog thread; after
    each cell the last LOG_TAIL bytes, if any, are shown on the terminal under the cell's name.
    A plug-in printing forever costs a bounded file and a bounded message."""

    def __init__(self, path: str):
        import threading

        self.path = path
        self.terminal = os.dup(2)
        self.fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_APPEND, 0o600)
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(self.fd, 1)
        os.dup2(self.fd, 2)
        self.dropped = 0
        threading.Thread(target=self._watch, daemon=True).start()

    def _watch(self) -> None:
        while True:
            time.sleep(0.05)
            with contextlib.suppress(OSError):
                size = os.fstat(self.fd).st_size
                if size > LOG_LIMIT:
                    os.ftruncate(self.fd, 0)
                    self.dropped += size

    def begin(self) -> None:
        sys.stdout.flush()
        sys.stderr.flush()
        os.ftruncate(self.fd, 0)
        self.dropped = 0

    def end(self, cell) -> None:
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
            text, total = tail(self.path)
            total += self.dropped
            if text:
                more = f", the last {len(text)} of {total} bytes" if total > len(text) else ""
                os.write(self.terminal, f"bodyschema: output of {cell.describe()}{more}:\n"
                         .encode() + text + (b"" if text.endswith(b"\n") else b"\n"))


def tail(path) -> tuple[bytes, int]:
    """(the last LOG_TAIL bytes of the file at `path`, its size); (b"", 0) if unreadable."""
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            fh.seek(max(0, size - LOG_TAIL))
            return fh.read(LOG_TAIL), size
    except OSError:
        return b"", 0


def _worker(conn, log_path=None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides what Ctrl-C stops
    # a process group of its own: a timed-out cell is killed with every process it started
    with contextlib.suppress(OSError):
        os.setpgid(0, 0)
    output = _Output(log_path) if log_path else None
    # the worker's start-up (interpreter, imports) is charged to its first cell, each later
    # warm-up (a learner's modules imported for the first time) to its own cell
    boot_cpu, boot_wall = time.process_time(), time.time() - _BORN[0] if _BORN else 0.0
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        cell, memory_gb = job
        t0, c0 = time.perf_counter(), time.process_time()
        _warm_up(cell)
        startup = {"startup_cpu_s": boot_cpu + time.process_time() - c0,
                   "startup_wall_s": boot_wall + time.perf_counter() - t0}
        boot_cpu = boot_wall = 0.0
        if output is not None:
            output.begin()
        conn.send(STARTED)
        try:
            _limit_memory(memory_gb)
            result = run_cell(cell)
        except MemoryError:
            result = failed(cell, "out-of-memory", f"the cell needed more than its memory limit "
                            f"of {memory_gb:g} GB (--cell-memory)")
        except BaseException as exc:  # noqa: BLE001 - reported, the worker goes on
            result = failed(cell, "crashed", f"{type(exc).__name__}: {exc}\n"
                            f"{traceback.format_exc(limit=-3)}")
        finally:
            _limit_memory(None)
        if output is not None:
            output.end(cell)
        result = _with_startup(result, startup)
        try:
            conn.send(result)
        except MemoryError:
            conn.send(failed(cell, "out-of-memory", f"the cell's result exceeded the memory "
                             f"limit of {memory_gb:g} GB"))


def _with_startup(result, startup: dict):
    """The cell's result with its worker's start-up and peak memory in artifacts[TIMING]."""
    index, rows, artifacts = result
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024   # Linux: kB
    timing = {**(artifacts or {}).get(TIMING, {}), **startup, "worker_peak_mb": peak_mb}
    return index, rows, {**(artifacts or {}), TIMING: timing}


_BORN: list = []   # when this worker's interpreter started (epoch seconds, from the parent)


# what a worker runs: the parent's import path first (the suite and `module:Class` plug-ins are
# found where the parent finds them), then the worker loop on the inherited socket
_BOOT = ("import sys, json; sys.path[:] = json.loads(sys.argv[1]); "
         "from suite.pool import _serve; _serve(int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], "
         "float(sys.argv[5]))")


def _serve(conn_fd: int, alive_fd: int, log_path: str, born: float = 0.0) -> None:
    """A worker's main (`_Process`): the cells come on socket `conn_fd`; `alive_fd`, the write end
    of the parent's sentinel pipe, stays open until this process ends; `born`, when the parent
    started it (epoch seconds)."""
    if born:
        _BORN[:] = [born]
    for fd in (conn_fd, alive_fd):
        os.set_inheritable(fd, False)   # a plug-in's child processes do not hold them
    _worker(Connection(conn_fd), log_path)


class _Process:
    """A worker process (`python -c _BOOT`) with what the pool uses of a multiprocessing.Process:
    pid, sentinel (readable once the process has ended), is_alive, kill, join, exitcode, close."""

    def __init__(self, log_path: str):
        parent, child = socket.socketpair()
        readable, alive = os.pipe()
        env = {**os.environ, "PYTHONSAFEPATH": "1"}   # see `safe_path`
        try:
            self._popen = subprocess.Popen(
                [sys.executable, *subprocess._args_from_interpreter_flags(), "-c", _BOOT,
                 json.dumps(sys.path), str(child.fileno()), str(alive), log_path,
                 repr(time.time())],
                pass_fds=(child.fileno(), alive), stdin=subprocess.DEVNULL, env=env)
        except BaseException:
            parent.close()
            os.close(readable)
            raise
        finally:
            child.close()
            os.close(alive)
        self.conn = Connection(parent.detach())
        self.sentinel = readable
        self.pid = self._popen.pid

    def is_alive(self) -> bool:
        return self._popen.poll() is None

    @property
    def exitcode(self):
        return self._popen.poll()

    def kill(self) -> None:
        with contextlib.suppress(ProcessLookupError):
            self._popen.kill()

    def join(self, timeout=None) -> None:
        with contextlib.suppress(subprocess.TimeoutExpired):
            self._popen.wait(timeout)

    def close(self) -> None:
        if self.sentinel is not None:
            os.close(self.sentinel)
            self.sentinel = None


@dataclass
class _Slot:
    process: _Process
    conn: object
    cell: object = None
    timeout_s: float | None = None
    deadline: float = float("inf")
    started: bool = False
    log: str = ""


@contextlib.contextmanager
def safe_path():
    """Processes started meanwhile do not put their current folder first on their import path:
    a worker starts as `python -c`, which would (a concurrent.py in the folder would run in every
    worker) before it takes the parent's path, on which that folder comes last. (`_Process` sets
    the variable in its workers' environment itself; this is for other children, e.g. Dask's.)"""
    before = os.environ.get("PYTHONSAFEPATH")
    os.environ["PYTHONSAFEPATH"] = "1"
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("PYTHONSAFEPATH", None)
        else:
            os.environ["PYTHONSAFEPATH"] = before


_LOGS: list = []   # this process's folder of worker logs (removed at exit)


def _log_path() -> str:
    import shutil
    import tempfile

    if not _LOGS:
        _LOGS.append(tempfile.mkdtemp(prefix="bodyschema-logs-"))
        atexit.register(shutil.rmtree, _LOGS[0], True)
    fd, path = tempfile.mkstemp(dir=_LOGS[0], prefix="worker-", suffix=".log")
    os.close(fd)
    return path


def _start() -> _Slot:
    log = _log_path()
    proc = _Process(log)
    return _Slot(proc, proc.conn, log=log)


def _stop(slot: _Slot) -> None:
    """Kill the worker and every process of its group (a plug-in's children included); the
    end of the output of the cell it had (a timeout, a crash) is shown on the terminal."""
    pid = slot.process.pid
    if slot.process.is_alive():
        slot.process.kill()
    _kill_group(pid)
    slot.process.join(timeout=5)
    slot.conn.close()
    slot.process.close()
    if slot.log:
        text, total = tail(slot.log) if slot.cell is not None else (b"", 0)
        if text:
            more = f", the last {len(text)} of {total} bytes" if total > len(text) else ""
            with contextlib.suppress(OSError):
                sys.stderr.flush()
                os.write(2, f"bodyschema: output of {slot.cell.describe()}{more}:\n".encode()
                         + text + (b"" if text.endswith(b"\n") else b"\n"))
        with contextlib.suppress(OSError):
            os.unlink(slot.log)


def _kill_group(pid) -> None:
    """SIGKILL to the process group `pid` leads (a worker's, `os.setpgid` in `_worker`), never
    to this process's own group."""
    if not pid:
        return
    try:
        if os.getpgid(pid) != pid:
            return
    except ProcessLookupError:
        pass   # the leader is gone; its group may live on
    if pid == os.getpgrp():
        return
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGKILL)


def _death(code) -> str:
    if code is not None and code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


# Workers outlive one protocol: `run all` pays the start-up of its workers once. They are
# stopped at exit, and killed and replaced after a timeout, a crash or an interrupt.
_SLOTS: list[_Slot] = []
# the workers were spawned with this import path and folder; a change (a test, an API user)
# restarts them, so `module:Class` specs resolve as they would in the caller
_SPAWNED_WITH: list = []


def _stop_all() -> None:
    while _SLOTS:
        slot = _SLOTS.pop()
        try:
            if slot.cell is None and slot.process.is_alive():
                slot.conn.send(None)
        except (BrokenPipeError, OSError):
            pass
        slot.process.join(timeout=0.5 if slot.cell is None else 0)
        _stop(slot)


atexit.register(_stop_all)


def run(cells, jobs: int, on_result, limits=None, on_start=None) -> None:
    """Run `cells` on `jobs` isolated workers, handed out in order. `limits(cell)` gives the
    cell's (timeout_s, memory_gb), None for no limit: a limit belongs to the cell, so one run
    may mix protocols of different limits (`bodyschema run all`). `on_start(cell)` is called as
    a cell is handed to a worker, `on_result(cell, (index, rows, artifacts))` in the parent for
    each cell as it ends (in completion order)."""
    queue = deque(cells)
    want = max(1, min(jobs, len(cells)))
    context = [list(sys.path), os.getcwd()]
    if _SPAWNED_WITH != context:
        _stop_all()
        _SPAWNED_WITH[:] = context
    _SLOTS[:] = [s for s in _SLOTS if s.process.is_alive()]
    while len(_SLOTS) < want:
        _SLOTS.append(_start())
    slots = _SLOTS[:want]
    try:
        while queue or any(s.cell is not None for s in slots):
            for i, slot in enumerate(slots):
                if slot.cell is None and queue:
                    cell = queue.popleft()
                    timeout_s, memory_gb = limits(cell) if limits else (None, None)
                    try:
                        slot.conn.send((cell, memory_gb))
                    except (BrokenPipeError, OSError):
                        slots[i] = slot = _replace(slot)
                        slot.conn.send((cell, memory_gb))
                    slot.cell, slot.timeout_s = cell, timeout_s
                    # until the worker says it has the cell: the time to start, not the cell's
                    slot.deadline, slot.started = time.monotonic() + START_LIMIT_S, False
                    if on_start is not None:
                        on_start(cell)
            busy = [s for s in slots if s.cell is not None]
            ready = wait([s.conn for s in busy] + [s.process.sentinel for s in busy],
                         timeout=0.2)
            for i, slot in enumerate(slots):
                if slot.cell is None:
                    continue
                if slot.conn in ready:
                    try:
                        result = slot.conn.recv()
                    except (EOFError, OSError):
                        result = None
                    if isinstance(result, str) and result == STARTED:   # the cell's clock starts now
                        slot.started = True
                        slot.deadline = (time.monotonic() + slot.timeout_s if slot.timeout_s
                                         else float("inf"))
                        continue
                    if result is not None:
                        cell, slot.cell = slot.cell, None
                        on_result(cell, result)
                        continue
                if slot.process.sentinel in ready or not slot.process.is_alive():
                    slot.process.join(timeout=1)
                    cell, code = slot.cell, slot.process.exitcode
                    slots[i] = _replace(slot)
                    on_result(cell, failed(cell, "crashed",
                                           f"the cell's process died ({_death(code)})"))
                elif time.monotonic() > slot.deadline:
                    cell, timeout_s, started = slot.cell, slot.timeout_s, slot.started
                    slots[i] = _replace(slot)
                    on_result(cell, failed(cell, "timeout", f"the cell ran longer than its limit "
                                           f"of {timeout_s:g} s (--cell-timeout)") if started
                              else failed(cell, "crashed", f"its worker did not start within "
                                          f"{START_LIMIT_S:g} s"))
    except BaseException:
        _stop_all()  # an interrupt: the running cells are lost, the finished ones are kept
        raise


def _replace(slot: _Slot) -> _Slot:
    _stop(slot)
    new = _start()
    _SLOTS[_SLOTS.index(slot)] = new
    return new
