"""The layers of the pipeline, as ``[tool.importlinter]`` in pyproject.toml states them.

import-linter builds the graph of every import in ``synth`` (module level and inside functions) and
checks the contracts: the layers point down, ``synth/problem/`` imports only the model, units,
materials, errors and the input readers, and no package's modules import each other in a circle.
The same check is shown to catch a planted import of ``synth.optimise`` inside ``synth/problem/``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")


def _lint(tree: Path) -> subprocess.CompletedProcess:
    """lint-imports on the ``synth`` package of ``tree`` with its pyproject.toml (no cache: a cache is not trusted)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(tree)  # the copy's synth, ahead of the installed (editable) one
    return subprocess.run(
        [str(LINT), "--no-cache", str(tree / "pyproject.toml")],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.fixture(scope="module")
def tree_copy(tmp_path_factory):
    """A copy of the package and its contracts, to plant imports in."""
    tree = tmp_path_factory.mktemp("tree")
    shutil.copytree(ROOT / "synth", tree / "synth", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tree / "pyproject.toml")
    return tree


def test_the_tree_keeps_every_contract():
    assert LINT.exists(), "import-linter is a test dependency (pip install -e '.[test]')"
    run = _lint(ROOT)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert "Contracts: 3 kept, 0 broken." in run.stdout


def test_a_planted_import_of_the_optimiser_inside_the_problem_package_is_caught(tree_copy):
    planted = tree_copy / "synth" / "problem" / "planted.py"
    # inside a function, where a reader of the module's head would not see it
    planted.write_text(
        '"""Planted by tests/test_layers.py."""\n\n\ndef f():\n    import synth.optimise.solve\n\n'
        "    return synth.optimise.solve\n"
    )
    try:
        run = _lint(tree_copy)
    finally:
        planted.unlink()
    assert run.returncode == 1, run.stdout[-2000:]
    assert "synth.problem is not allowed to import synth.optimise" in run.stdout
    assert "synth.problem.planted -> synth.optimise.solve" in run.stdout
    assert "BROKEN" in run.stdout


def test_a_planted_cycle_between_modules_of_a_package_is_caught(tree_copy):
    planted = tree_copy / "synth" / "model" / "planted.py"
    lsm = tree_copy / "synth" / "model" / "lsm.py"
    original = lsm.read_text()
    planted.write_text('"""Planted by tests/test_layers.py."""\n\nfrom synth.model import lsm\n')
    lsm.write_text(original + "\n\ndef _planted():\n    from synth.model import planted\n\n    return planted\n")
    try:
        run = _lint(tree_copy)
    finally:
        planted.unlink()
        lsm.write_text(original)
    assert run.returncode == 1, run.stdout[-2000:]
    assert "No cycles are allowed in synth.model" in run.stdout


def _function_level_imports(path: Path):
    """(line number, the import's lines, the line above) of every import inside a function or class."""
    import ast

    source = path.read_text()
    lines = source.splitlines()
    tree = ast.parse(source)
    top = {id(node) for node in tree.body}
    guarded = set()  # imports under a module-level if/try (TYPE_CHECKING, optional dependencies)
    for node in tree.body:
        if isinstance(node, (ast.If, ast.Try)):
            guarded.update(id(n) for n in ast.walk(node))
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)) and id(node) not in top and id(node) not in guarded:
            yield (
                node.lineno,
                "\n".join(lines[node.lineno - 1 : node.end_lineno]),
                lines[node.lineno - 2] if node.lineno > 1 else "",
            )


def test_every_import_inside_a_function_says_why_it_is_there():
    """Imports sit at the head of their module, where a reader sees the real graph; the few that start-up
    time needs inside a function (heavy libraries, stages the command line imports only when it runs
    them) carry a one-line ``# lazy:`` reason."""
    missing = []
    for path in sorted((ROOT / "synth").rglob("*.py")):
        for lineno, line, above in _function_level_imports(path):
            if "# lazy:" not in line and not above.strip().startswith("# lazy:"):
                missing.append(f"{path.relative_to(ROOT)}:{lineno}: {line.strip().splitlines()[0]}")
    assert not missing, "imports inside functions without a '# lazy:' reason:\n" + "\n".join(missing)


def test_the_lazy_import_check_finds_an_import_without_a_reason(tmp_path):
    planted = tmp_path / "m.py"
    planted.write_text(
        "import os\n\n\ndef f():\n    import json\n\n    return json, os\n\n\ndef g():\n"
        "    import pandas  # lazy: pandas (start-up time)\n\n    return pandas\n"
    )
    found = [line.strip() for _, line, _ in _function_level_imports(planted)]
    assert found == ["import json", "import pandas  # lazy: pandas (start-up time)"]
    assert [f for f in found if "# lazy:" not in f] == ["import json"]


def test_the_command_line_starts_without_the_heavy_libraries():
    """What the lazy imports are for: ``import synth.cli`` (every command's start) loads none of them."""
    code = (
        "import sys, synth.cli, synth.api, synth.problem; heavy = ('matplotlib', 'pandas', 'scipy', 'control', "
        "'pint', 'dask', 'openpyxl', 'pyarrow'); print(sorted(k for k in heavy if k in sys.modules))"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"
