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
    return subprocess.run([str(LINT), "--no-cache", str(tree / "pyproject.toml")], cwd=tree, env=env,
                          capture_output=True, text=True, timeout=120)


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
    planted.write_text('"""Planted by tests/test_layers.py."""\n\n\ndef f():\n    import synth.optimise.solve\n\n'
                       '    return synth.optimise.solve\n')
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
