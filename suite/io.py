"""Atomic writes: an output file is either the old one or the complete new one, never half.
And the reading of files a user hands in (`read_input`, `file_digest`): a missing file, a broken
link, a folder, a FIFO or device (which would block or never end), an unreadable or empty file
is refused with a `UsageError` that names it and says what it is, before anything reads it."""
from __future__ import annotations

import hashlib
import json
import os
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .protocol import UsageError


@contextmanager
def atomic_path(path: str | Path):
    """Yields a temporary path beside `path`; on success it replaces `path` in one step."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would make outputs private
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _open_input(path, what: str, error):
    """A binary file object of the regular file `path`; `error(message)` otherwise."""
    path = Path(path)
    if path.is_symlink() and not path.exists():
        raise error(f"{what} {path}: a broken symbolic link (to {os.readlink(path)}, which "
                    "does not exist)")
    if not path.exists():
        raise error(f"{what} {path}: no such file")
    if path.is_dir():
        raise error(f"{what} {path}: is a folder, not a file")
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then tells what it is
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise error(f"{what} {path}: cannot be opened: {exc.strerror}") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else
                "a socket" if stat.S_ISSOCK(mode) else
                "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "not a regular file")
        raise error(f"{what} {path}: is {kind}, not a regular file")
    os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


def read_input(path, what: str = "file", error=None) -> bytes:
    """The bytes of a file a user hands in (`what` names it in messages: "recording", "--data").
    A missing file, broken link, folder, non-regular file (FIFO, socket, device), unreadable or
    empty file raises `error` (default suite.protocol.UsageError) with what it is."""
    error = error or UsageError
    with _open_input(path, what, error) as fh:
        try:
            data = fh.read()
        except OSError as exc:
            raise error(f"{what} {path}: cannot be read: {exc.strerror}") from None
    if not data:
        raise error(f"{what} {path}: the file is empty")
    return data


def file_digest(path, what: str = "file", error=None) -> str:
    """SHA-256 (hex) of the contents of a file a user hands in, refused as `read_input` does."""
    error = error or UsageError
    h = hashlib.sha256()
    size = 0
    with _open_input(path, what, error) as fh:
        try:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
                size += len(block)
        except OSError as exc:
            raise error(f"{what} {path}: cannot be read: {exc.strerror}") from None
    if not size:
        raise error(f"{what} {path}: the file is empty")
    return h.hexdigest()


def write_text(path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json(path, obj) -> None:
    """Strict JSON: NaN and infinities become null (a bare NaN is not JSON)."""
    write_text(path, json.dumps(_finite(obj), indent=2, sort_keys=False, default=_jsonable,
                                allow_nan=False) + "\n")


def read_json(path):
    return json.loads(Path(path).read_text())


def _finite(value):
    import math

    import numpy as np

    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def write_arrays(path, tree: dict) -> None:
    """A dict of dicts of arrays as one .npz, keys joined by '/'."""
    import numpy as np

    flat = {}

    def walk(prefix, node):
        if isinstance(node, dict):
            for k, v in node.items():
                walk(f"{prefix}/{k}" if prefix else str(k), v)
        else:
            flat[prefix] = np.asarray(node)

    walk("", tree)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **flat)


def read_arrays(path) -> dict:
    """The dict of dicts that write_arrays saved."""
    import numpy as np

    out: dict = {}
    with np.load(path, allow_pickle=False) as npz:
        for key in npz.files:
            node = out
            *parents, leaf = key.split("/")
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = npz[key]
    return out


def _jsonable(value):
    import numpy as np
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)
