"""Protocols: one module per figure or table of the thesis, each defining `PROTOCOL`.

Protocols of the generic kinds of data (kinematics, dynamics) are modules of this package. A
study with code of its own (chapter 7's ARMAR-IIIb, the illustrations of chapters 3-4, the
decomposition of chapter 5) is a subpackage: its data, recording format, adapters, the thesis's
numbers, figures and scenes beside its protocol modules, which are the ones named like a
protocol id (`fig_*`, `table_*`, `cmp_*`). Other packages can add protocols through the
entry-point group `bodyschema.protocols` (an entry point naming a Protocol object).
"""
from __future__ import annotations

import importlib
import pkgutil
import re
from importlib.metadata import entry_points

from suite.protocol import Protocol, UsageError

__all__ = ["available", "get"]

PROTOCOL_MODULE = ("fig_", "table_", "cmp_")  # the protocol modules of a study subpackage


def _modules():
    """Names of the modules that may define PROTOCOL, without importing a study's other code."""
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        if not info.ispkg:
            yield f"{__name__}.{info.name}"
            continue
        study = importlib.import_module(f"{__name__}.{info.name}")
        for sub in sorted(pkgutil.iter_modules(study.__path__), key=lambda i: i.name):
            if not sub.ispkg and sub.name.startswith(PROTOCOL_MODULE):
                yield f"{study.__name__}.{sub.name}"


def available() -> dict[str, Protocol]:
    found: dict[str, Protocol] = {}
    for name in _modules():
        proto = getattr(importlib.import_module(name), "PROTOCOL", None)
        if isinstance(proto, Protocol):
            if proto.id in found:
                raise UsageError(f"protocol id {proto.id!r} is defined twice (again in {name})")
            found[proto.id] = proto
    for ep in entry_points(group="bodyschema.protocols"):
        proto = ep.load()
        if isinstance(proto, Protocol):
            found.setdefault(proto.id, proto)
    return dict(sorted(found.items(), key=lambda kv: _order(kv[0])))


def _order(pid: str):
    # fig-6.3a before fig-6.10: compare the numeric parts as numbers
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", pid)]


def get(pid: str) -> Protocol:
    protos = available()
    if pid not in protos:
        raise UsageError(f"unknown protocol {pid!r}; available: {', '.join(protos)}")
    return protos[pid]
