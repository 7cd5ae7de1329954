"""The package's layers (docs/architecture.md), read from the source: every import of a module of
walkassist goes to its own layer or a lower one, at module level; no module of the gait layer keeps
state that its functions change (a hidden cache); the gait layer imports no SciPy subpackage a
prediction does not use."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "src" / "walkassist"
#: The layers, lowest first; a top-level module or package not named here is the shared core.
LAYERS = ("core", "model", "device", "gait", "optimize", "report", "study", "cli")
#: Sub-layers of the gait layer, lowest first.
GAIT_LAYERS = ("data", "nlp", "problems")
MUTATING_METHODS = {"append", "extend", "update", "setdefault", "pop", "popitem", "clear", "add", "insert", "remove"}


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        yield path, parts


def _rank(parts) -> tuple[int, int]:
    """(layer, gait sub-layer) of a module's path parts inside walkassist; the package's own
    ``__init__`` (the facade: ``walkassist.HumanModel``, ``walkassist.codesign``) is above every layer."""
    if tuple(parts) == ("__init__",):
        return len(LAYERS), -1
    top = parts[0] if parts else ""
    layer = LAYERS.index(top) if top in LAYERS else 0
    sub = GAIT_LAYERS.index(parts[1]) if top == "gait" and len(parts) > 2 and parts[1] in GAIT_LAYERS else -1
    return layer, sub


def _imports(path: Path, parts):
    """(line, imported module's parts, inside a function) of every import of walkassist."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = list(parts[:-1]) if parts[-1] != "__init__" else list(parts[:-1])
    functions = [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]
    inner = {id(sub) for f in functions for sub in ast.walk(f)}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)]
                target = base + (node.module.split(".") if node.module else [])
                names = [target + [a.name] for a in node.names] if not node.module else [target]
            elif (node.module or "").startswith("walkassist"):
                names = [node.module.split(".")[1:]]
            else:
                continue
        elif isinstance(node, ast.Import):
            names = [a.name.split(".")[1:] for a in node.names if a.name.split(".")[0] == "walkassist"]
        else:
            continue
        for name in names:
            yield node.lineno, tuple(name), id(node) in inner


def test_every_import_goes_down_the_layers():
    upward = []
    for path, parts in _modules():
        here = _rank(parts)
        for line, target, _ in _imports(path, parts):
            there = _rank(target)
            if there[0] > here[0] or (there[0] == here[0] == LAYERS.index("gait") and there[1] > here[1] >= 0):
                upward.append(f"{path.relative_to(ROOT)}:{line} imports {'.'.join(target)}")
    assert not upward, "\n".join(upward)


def test_imports_are_at_module_level_outside_the_cli():
    """The CLI imports the API inside its commands so that ``--help`` and usage errors need no solver,
    and the facade's ``walkassist.codesign`` is imported on first use (PEP 562) for the same reason."""
    inside = [f"{path.relative_to(ROOT)}:{line} imports {'.'.join(target)}" for path, parts in _modules()
              if parts[0] != "cli" and parts != ("__init__",)
              for line, target, in_function in _imports(path, parts) if in_function]
    assert not inside, "\n".join(inside)


def _mutated_module_names(tree: ast.Module) -> set[str]:
    names = {t.id for node in tree.body if isinstance(node, (ast.Assign, ast.AnnAssign))
             for t in (node.targets if isinstance(node, ast.Assign) else [node.target]) if isinstance(t, ast.Name)}
    mutated = set()
    for function in (n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))):
        for node in ast.walk(function):
            if isinstance(node, ast.Global):
                mutated.update(n for n in node.names if n in names)
            elif isinstance(node, (ast.Assign, ast.AugAssign)):
                for target in (node.targets if isinstance(node, ast.Assign) else [node.target]):
                    if isinstance(target, ast.Subscript) and isinstance(target.value, ast.Name):
                        mutated.add(target.value.id)
            elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                  and isinstance(node.func.value, ast.Name) and node.func.attr in MUTATING_METHODS):
                mutated.add(node.func.value.id)
    return mutated & names


@pytest.mark.parametrize("layer", ["gait"])
def test_no_module_keeps_state_its_functions_change(layer):
    """Built NLPs live in an explicit :class:`walkassist.gait.NLPCache` passed to the solves."""
    found = {}
    for path in sorted((ROOT / layer).rglob("*.py")):
        mutated = _mutated_module_names(ast.parse(path.read_text(encoding="utf-8")))
        if mutated:
            found[str(path.relative_to(ROOT))] = sorted(mutated)
    assert not found, found


def test_the_checks_see_an_upward_import_and_a_module_cache(tmp_path):
    """The two checks above can fail: an import from a higher layer and a module-level dict filled
    by a function are found."""
    model = ("model", "human")
    assert _rank(model) < _rank(("gait", "problems", "predict"))
    path = tmp_path / "probe.py"
    path.write_text("from ..gait import predict\n_CACHE = {}\n\ndef get(k):\n    _CACHE[k] = 1\n")
    assert [t for _, t, _ in _imports(path, ("model", "probe"))] == [("gait",)]
    assert _mutated_module_names(ast.parse(path.read_text())) == {"_CACHE"}


def test_the_gait_layer_imports_no_scipy_subpackage_a_prediction_does_not_use():
    """``scipy.interpolate``, ``scipy.optimize`` and ``scipy.linalg`` are imported where lab data,
    markers, the muscles' start and the second-order check use them: at module level they cost
    every ``walkassist gait`` 0.5 s of its import (1.0 s -> 0.5 s, measured 2026-12-24), and a
    torque-driven prediction uses none of them."""
    import subprocess
    import sys

    code = ("import sys, walkassist.gait, walkassist.gait.problems.multistart; "
            "print(sorted(m for m in ('scipy.interpolate', 'scipy.optimize', 'scipy.linalg') if m in sys.modules))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "[]", loaded
