"""The layers' import rules, read from the source: learners/ imports neither the harness nor the
protocols, and the harness and the protocols import from learners/ only public names (no name
starting with `_`; from a module with `__all__`, only names in it; a submodule of a package with
`__all__`, such as `learners.kbm.geometry`, only when the package lists it)."""
import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _sources(*folders):
    return sorted(p for f in folders for p in (ROOT / f).rglob("*.py"))


def _public(module: str, name: str) -> bool:
    if name.startswith("_"):
        return False
    names = getattr(importlib.import_module(module), "__all__", None)
    return names is None or name in names


def _public_module(module: str) -> bool:
    parts = module.split(".")
    if any(p.startswith("_") for p in parts):
        return False
    # learners' own __all__ is the registry's; its plug-in modules are public by the plug-in
    # contract, so the rule on listed submodules starts below the top level
    return all(_public(".".join(parts[:i]), parts[i]) for i in range(2, len(parts)))


def _learner_imports(path: Path):
    """(line, module, name) of every use of a learners name in one file; name None for a
    module imported whole."""
    for node in ast.walk(ast.parse(path.read_bytes())):
        if isinstance(node, ast.ImportFrom) and not node.level and node.module \
                and node.module.split(".")[0] == "learners":
            yield node.lineno, node.module, None
            for alias in node.names:
                yield node.lineno, node.module, alias.name
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "learners":
                    yield node.lineno, alias.name, None
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                and node.value.id == "learners":
            yield node.lineno, "learners", node.attr


def test_learners_import_neither_the_harness_nor_the_protocols():
    bad = []
    for path in _sources("learners"):
        for node in ast.walk(ast.parse(path.read_bytes())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            else:
                continue
            bad += [f"{path.relative_to(ROOT)}:{node.lineno} {n}" for n in names
                    if n.split(".")[0] in ("suite", "protocols")]
    assert not bad, bad


@pytest.mark.parametrize("folder", ["suite", "protocols"])
def test_the_harness_and_the_protocols_use_only_public_learner_names(folder):
    bad = []
    for path in _sources(folder):
        for line, module, name in _learner_imports(path):
            ok = _public_module(module) if name is None else _public(module, name)
            if not ok:
                bad.append(f"{path.relative_to(ROOT)}:{line} {module} {name or ''}")
    assert not bad, bad


@pytest.mark.parametrize("package", ["learners", "learners.kbm", "learners.kbm.geometry"])
def test_every_listed_name_exists(package):
    module = importlib.import_module(package)
    for name in module.__all__:
        assert hasattr(module, name) or importlib.import_module(f"{package}.{name}"), name
