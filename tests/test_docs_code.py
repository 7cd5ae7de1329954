"""Every Python block of README.md and docs/*.md parses, every name it imports from walkassist
exists, and every call of such a name passes only keywords its signature has (the blocks that need
a gait solve are not run; tests/test_tutorial_snippets.py runs some)."""

import ast
import importlib
import importlib.util
import inspect
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def python_blocks(path: Path):
    """(line, source) of every ```python block of a page."""
    text = path.read_text(encoding="utf-8")
    for match in re.finditer(r"```python\n(.*?)```", text, re.S):
        yield text[:match.start()].count("\n") + 2, match.group(1)


def missing_imports(tree: ast.AST) -> list[str]:
    """The walkassist modules and names a block imports that do not exist."""
    missing = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "walkassist":
            module = importlib.import_module(node.module)
            missing += [f"{node.module}.{alias.name}" for alias in node.names
                        if not hasattr(module, alias.name) and importlib.util.find_spec(f"{node.module}.{alias.name}") is None]
        elif isinstance(node, ast.Import):
            missing += [alias.name for alias in node.names
                        if alias.name.split(".")[0] == "walkassist" and importlib.util.find_spec(alias.name) is None]
    return missing


def unknown_keywords(tree: ast.AST) -> list[str]:
    """``name(keyword=...)`` calls of names the block imports from walkassist whose signature has
    no such parameter (and no ``**kwargs``)."""
    imported = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "walkassist":
            module = importlib.import_module(node.module)
            imported.update({alias.asname or alias.name: getattr(module, alias.name)
                             for alias in node.names if hasattr(module, alias.name)})
    unknown = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and callable(imported.get(node.func.id))):
            continue
        try:
            parameters = inspect.signature(imported[node.func.id]).parameters
        except (TypeError, ValueError):  # no signature to check
            continue
        if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values()):
            continue
        unknown += [f"{node.func.id}({k.arg}=...)" for k in node.keywords if k.arg is not None and k.arg not in parameters]
    return unknown


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.name)
def test_every_python_block_parses_and_uses_walkassist_names_and_keywords_that_exist(path):
    problems = []
    for line, source in python_blocks(path):
        try:
            tree = ast.parse(source)
        except SyntaxError as error:
            problems.append(f"{path.name}:{line}: {error}")
            continue
        problems += [f"{path.name}:{line}: imports {name}, which does not exist" for name in missing_imports(tree)]
        problems += [f"{path.name}:{line}: calls {call}, a keyword the function does not take"
                     for call in unknown_keywords(tree)]
    assert not problems, "\n".join(problems)


def test_the_check_sees_a_missing_name():
    """The check itself: a name that does not exist is reported (so the test above can fail)."""
    assert missing_imports(ast.parse("from walkassist.gait import predict, no_such_function")) == [
        "walkassist.gait.no_such_function"]
    assert missing_imports(ast.parse("import walkassist.no_such_module")) == ["walkassist.no_such_module"]


def test_the_check_sees_a_keyword_the_function_does_not_take():
    """A removed keyword (step 1's former ``seed``) is reported; the function's own are not."""
    block = "from walkassist.study.trials import design_on_mean\ndesign_on_mean(t, stiffness=5000.0, seed=2023)"
    assert unknown_keywords(ast.parse(block)) == ["design_on_mean(seed=...)"]


#: A repository path as the pages write it (``tests/device/test_devices.py``, ``examples/x.toml``).
REPOSITORY_PATH = re.compile(r"(?<![\w/.-])((?:tests|benchmarks|examples|tools|src/walkassist|docs)/[\w/.-]*\w"
                             r"\.(?:py|toml|csv|json|md|mot|sto|osim|c3d|png|txt|xml))")


def missing_paths(text: str) -> list[str]:
    """The repository paths a page names that do not exist."""
    return [m.group(1) for m in REPOSITORY_PATH.finditer(text) if not (ROOT / m.group(1)).exists()]


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.name)
def test_every_repository_path_a_page_names_exists(path):
    assert not missing_paths(path.read_text(encoding="utf-8"))


def test_the_path_check_sees_a_moved_file():
    assert missing_paths("checked in tests/test_devices.py and tests/device/test_devices.py") == [
        "tests/test_devices.py"]
