"""Every Python block of README.md and docs/*.md parses, and every name it imports from walkassist
exists (the blocks that need a gait solve are not run; tests/test_tutorial_snippets.py runs some)."""

import ast
import importlib
import importlib.util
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


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.name)
def test_every_python_block_parses_and_imports_names_that_exist(path):
    problems = []
    for line, source in python_blocks(path):
        try:
            tree = ast.parse(source)
        except SyntaxError as error:
            problems.append(f"{path.name}:{line}: {error}")
            continue
        problems += [f"{path.name}:{line}: imports {name}, which does not exist" for name in missing_imports(tree)]
    assert not problems, "\n".join(problems)


def test_the_check_sees_a_missing_name():
    """The check itself: a name that does not exist is reported (so the test above can fail)."""
    assert missing_imports(ast.parse("from walkassist.gait import predict, no_such_function")) == [
        "walkassist.gait.no_such_function"]
    assert missing_imports(ast.parse("import walkassist.no_such_module")) == ["walkassist.no_such_module"]
