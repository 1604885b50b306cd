"""A content-addressed cache of finished cells, so a rerun or a resumed run computes only what is
missing.

The key of a cell is a SHA-256 of everything that determines its rows and arrays: protocol id (that
of `Protocol.cells_of` when a protocol reads another's experiment), data function, schedule,
learner spec, every parameter, repetition, seed, whether it records, the contents (SHA-256) of the
files its parameters name for its data function to read (a recording given with `--data`:
`suite.data.reads_files`, `Cell.files`, hashed once per run by `runner.prepare`, so a file
overwritten in place is a new experiment whatever its name and time stamp), and a fingerprint of
the code it runs: the source of the learner's module and of the data function's module, with every
module of this project (suite, learners, robots) or of a plug-in's own package they import,
followed statically through their import statements (`from ..linear import ...`, `from . import
basis`, parent packages' __init__), learners named inside the spec (a decomposition's inner
learners), the models and tables under robots/, and the harness files that shape a cell's rows
(suite/schedules.py, suite/protocol.py with the random streams, suite/worker.py, suite/metrics.py).
So a change to LWPR recomputes LWPR's cells only, and a change to the KBM basis every KBM cell. Not
in it: protocols (a cell carries all their parameters; a data function defined in a protocol file
is followed like any module), figures, claims, reports and recordings, which are redrawn from the
rows on every run.

The store is diskcache (SQLite with atomic transactions, safe with several processes); an entry
that cannot be read is deleted and recomputed, never trusted. Only cells whose rows are all `ok`
or `invalid` are stored: failed, skipped, timed-out, out-of-memory and crashed cells run again.
Location: $BODYSCHEMA_CACHE, else `.cache/bodyschema` in the current folder.
"""
from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
import os
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
PROJECT = ("suite", "learners", "robots", "protocols")
ALWAYS = ("suite.schedules", "suite.protocol", "suite.worker", "suite.metrics")
CACHEABLE = {"ok", "invalid"}
FORMAT = 2  # bump when the stored value's layout or the key's recipe changes


def default_folder() -> Path:
    return Path(os.environ.get("BODYSCHEMA_CACHE") or Path.cwd() / ".cache" / "bodyschema")


def _origin(name: str) -> Path | None:
    """The source file of module `name`, or None. The project's own modules are found in the
    repository without importing anything (find_spec imports a submodule's parent packages,
    e.g. suite.plotting and with it matplotlib, which made a cold cache's first keys slow)."""
    if name.split(".")[0] in PROJECT:
        base = REPO.joinpath(*name.split("."))
        for path in (base.with_name(base.name + ".py"), base / "__init__.py"):
            if path.is_file():
                return path
        return None
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError, AttributeError):
        return None
    return Path(spec.origin) if spec and spec.origin and spec.origin.endswith(".py") else None


def _imports(name: str, path: Path, roots: tuple) -> set[str]:
    """Modules under `roots` that module `name` (file `path`) imports, and its parents."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = {".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 1)}
    for node in ast.walk(ast.parse(path.read_bytes())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[:len(parts) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            found.add(base)
            found |= {f"{base}.{a.name}" for a in node.names}  # submodules imported by name
    return {m for m in found if m and m.split(".")[0] in roots}


@functools.lru_cache(maxsize=512)
def code_fingerprint(modules: tuple[str, ...], shallow: tuple[str, ...] = ALWAYS) -> str:
    """SHA-256 of the source of `modules` and of every module of the project (or of their own
    top-level packages) they import, transitively; of the `shallow` modules' own files only
    (the harness files that shape rows, without the reports and recordings they import); plus
    the robot models."""
    roots = tuple(dict.fromkeys((*PROJECT, *(m.split(".")[0] for m in modules))))
    seen: dict[str, Path] = {m: p for m in shallow if (p := _origin(m)) is not None}
    todo = list(modules)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        path = _origin(name)
        if path is None:
            continue
        seen[name] = path
        todo += sorted(_imports(name, path, roots) - set(seen))
    h = hashlib.sha256()
    data = sorted(p for p in (REPO / "robots").glob("*") if p.suffix in (".xml", ".toml"))
    for path in sorted(set(seen.values())) + data:
        h.update(str(path).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _learner_modules(spec: str) -> list[str]:
    """The modules of a learner spec's class and of learners named among its parameters."""
    import learners

    out = []
    try:
        parsed = learners.parse_spec(spec)
    except learners.LearnerError:
        return out
    reg = learners.available()
    name = parsed.name
    out.append((reg[name].value if name in reg else name).partition(":")[0])
    for value in parsed.params.values():
        for item in (value if isinstance(value, (tuple, list)) else (value,)):
            if isinstance(item, str) and item.partition(":")[0] in reg:
                out += _learner_modules(item)
    return out


def cell_key(cell) -> str:
    modules = tuple(sorted({cell.data.partition(":")[0], *_learner_modules(cell.learner)}))
    parts = [FORMAT, cell.stream or cell.protocol, cell.data, cell.schedule, cell.learner,
             repr(cell.params), cell.repetition, cell.seed, cell.record,
             code_fingerprint(modules)]
    if cell.files:  # the contents of the files it reads (the keys of other cells unchanged)
        parts.append(cell.files)
    return hashlib.sha256(repr(parts).encode()).hexdigest()


class CellCache:
    def __init__(self, folder: str | Path | None = None):
        import diskcache

        self.folder = Path(folder) if folder else default_folder()
        self.db = diskcache.Cache(str(self.folder), size_limit=2**40, eviction_policy="none")

    def get(self, cell):
        key = cell_key(cell)
        try:
            value = self.db.get(key)
        except Exception:  # noqa: BLE001 - unreadable: recompute
            value = None
            self.db.delete(key)
        if value is None:
            return None
        try:
            index, rows, artifacts = value
            assert isinstance(rows, list) and rows and isinstance(artifacts, dict)
            assert all(r["status"] in CACHEABLE for r in rows)
        except Exception:  # noqa: BLE001 - not what this cache writes: recompute
            self.db.delete(key)
            return None
        return cell.index, cell.own_rows(rows), artifacts  # maybe stored by a sharing protocol

    def put(self, cell, result) -> bool:
        _, rows, artifacts = result
        if not rows or any(r.get("status") not in CACHEABLE for r in rows):
            return False
        self.db.set(cell_key(cell), (cell.index, rows, artifacts), tag=cell.protocol)
        return True

    def info(self, protocol: str | None = None) -> dict:
        tags: dict[str, int] = {}
        for key in self.db.iterkeys():
            _, tag = self.db.get(key, tag=True)
            tags[tag] = tags.get(tag, 0) + 1
        if protocol:
            tags = {protocol: tags.get(protocol, 0)}
        return {"folder": str(self.folder), "cells": tags, "bytes": self.db.volume()}

    def clear(self, protocol: str | None = None) -> int:
        if protocol:
            return self.db.evict(protocol)
        return self.db.clear()

    def close(self) -> None:
        self.db.close()
