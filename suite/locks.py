"""One writer per output folder: `output_lock(folder)` holds `folder/.bodyschema.lock` (an
exclusive flock on a file naming the holder's pid and command) while a run writes into the
folder. A second run waits, saying who holds it, and gives up after `wait_s` seconds with a
UsageError (exit 2). The kernel releases the lock of a process that dies, so a stale lock of a
dead pid is taken over at once; the file is removed on release (a waiter that got the lock on a
removed file tries again). Reentrant within a process (`run all` locks once per folder)."""
from __future__ import annotations

import contextlib
import fcntl
import os
import sys
import threading
import time
from pathlib import Path

from .protocol import UsageError

NAME = ".bodyschema.lock"
_HELD: dict[str, list] = {}   # folder -> [fd, depth], this process's locks
_GUARD = threading.Lock()


def alive(pid: int) -> bool:
    """Whether process `pid` exists (this user's or another's)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _holder(path: Path) -> str:
    try:
        pid, _, command = path.read_text().partition("\n")
        return f"pid {int(pid)}" + (f" ({command.strip()})" if command.strip() else "")
    except (OSError, ValueError):
        return "another run"


def _try(path: Path):
    """An fd holding the lock on `path`, or None when another process holds it."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    try:  # the file may have been removed by the holder that just released it
        same = os.fstat(fd).st_ino == os.stat(path, follow_symlinks=False).st_ino
    except FileNotFoundError:
        same = False
    if not same:
        os.close(fd)
        return False
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n{' '.join(sys.argv)}\n".encode())
    return fd


@contextlib.contextmanager
def output_lock(folder, wait_s: float | None = None, say=None):
    """Hold the output lock of `folder` (created if missing). Waits for another holder,
    telling `say` (default: stderr) once; UsageError after `wait_s` seconds (None: no limit)."""
    folder = Path(folder)
    key = str(folder.resolve())
    with _GUARD:
        if key in _HELD:
            _HELD[key][1] += 1
            held = True
        else:
            held = False
    if held:
        try:
            yield
        finally:
            with _GUARD:
                _HELD[key][1] -= 1
        return
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / NAME
    start, told = time.monotonic(), False
    while True:
        fd = _try(path)
        if fd:
            break
        if fd is None:
            waited = time.monotonic() - start
            if wait_s is not None and waited >= wait_s:
                raise UsageError(f"output folder {folder}: {_holder(path)} is writing into it; "
                                 f"gave up after {wait_s:g} s (--wait SECONDS waits longer; or "
                                 "choose another --out)")
            if not told:
                (say or (lambda m: print(m, file=sys.stderr, flush=True)))(
                    f"bodyschema: output folder {folder} is being written by {_holder(path)}; "
                    "waiting for it to finish" + (f" (at most {wait_s:g} s, --wait)"
                                                 if wait_s is not None else ""))
                told = True
        time.sleep(0.2)
    with _GUARD:
        _HELD[key] = [fd, 1]
    try:
        yield
    finally:
        with _GUARD:
            _HELD[key][1] -= 1
            last = _HELD[key][1] == 0
            if last:
                del _HELD[key]
        if last:
            with contextlib.suppress(OSError):
                os.unlink(path)     # while still holding it: a waiter then tries again
            os.close(fd)
