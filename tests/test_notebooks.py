"""Every notebook in notebooks/ runs as a user runs it: a copy in a folder outside the repository, on a fresh
kernel with the default backend (inline; MPLBACKEND unset), on the public API only. Each plotting cell shows an
image, and the concluding assertions run (committed without outputs)."""

from __future__ import annotations

import ast
import os
import re
import shutil
import time

import pytest

from tests.conftest import ROOT

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
NAMES = [p.name for p in NOTEBOOKS]

#: What each notebook must print: its conclusions, so a silent change shows.
EXPECTED = {
    "paper_experiments.ipynb": ("conclusions hold", "grid-tuned", "phase lag at"),
    "pareto_sweeps.ipynb": ("verified; 50 mm steps buy",),
    "parameter_influence.ipynb": ("the paper's design rules hold",),
    "built_unit.ipynb": ("the built optimum beats the frictionless one built",),
    "cam.ipynb": ("no mechanism gets under the floor", "the cam beats the best spring layout"),
    "layouts.ipynb": (
        "two groups beat one offset",
        "a third group adds nothing there",
        "but pays at",
        "infeasible within the default",
    ),
}

#: The modules a notebook may import from synth: the package, its shipped problems, and the model functions
#: the API reference documents (docs/api.md).
PUBLIC = {
    "synth",
    "synth.examples",
    "synth.model",
    "synth.model.lsm",
    "synth.model.torsion_bar",
    "synth.model.layout",
    "synth.model.cam",  # the cam LSM's force law and outline (issue 22: cam.ipynb draws them)
}

#: A cell that draws: pyplot, a result's or an Axes' plot(), or a Figure displayed.
PLOTS = re.compile(r"\.plot\(|\bplt\.|display\(fig|^fig\s*$", re.M)


def _code(book):
    return [c for c in book.cells if c.cell_type == "code"]


def test_every_notebook_is_tested():
    assert {"paper_experiments.ipynb", "pareto_sweeps.ipynb", "parameter_influence.ipynb"} <= set(NAMES)
    assert set(EXPECTED) == set(NAMES)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=NAMES)
def test_notebook_is_committed_clean_on_the_public_api(path):
    import nbformat

    book = nbformat.read(path, as_version=4)
    code = _code(book)
    assert code, "a notebook without code"
    assert not any(c.get("outputs") or c.get("execution_count") for c in code), "committed with outputs"
    first = book.cells[0]
    assert first.cell_type == "markdown" and first.source.startswith("# ") and "own" in first.source, (
        "the first cell says what the notebook shows and what to change for one's own problem"
    )
    assert "assert" in code[-1].source, "the last code cell checks the conclusion"
    for cell in code:
        tree = ast.parse("\n".join(line for line in cell.source.splitlines() if not line.lstrip().startswith("%")))
        for node in ast.walk(tree):
            modules = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            for module in modules:
                if module.split(".")[0] == "synth":
                    assert module in PUBLIC, f"{path.name} imports {module}: not public"
            if isinstance(node, ast.Attribute | ast.Name):
                name = node.attr if isinstance(node, ast.Attribute) else node.id
                assert not (name.startswith("_") and not name.startswith("__")), f"{path.name} uses {name}"
        assert "problems/" not in cell.source.replace("synth sweep problems/", ""), "load through synth.examples"
        assert "front_figure" not in cell.source and "influence_figure" not in cell.source


class _Executed(dict):
    """Each notebook executed once, on first use, from a copy in a temporary folder, with the kernel's default
    backend: (book, error, seconds) by name. On first use only, so that the workers of ``pytest -n`` each run the
    notebooks of their own tests, not every notebook."""

    def __init__(self, tmp_path_factory):
        super().__init__()
        self.factory = tmp_path_factory

    def __missing__(self, name):
        import nbformat
        from nbclient import NotebookClient

        path = next(p for p in NOTEBOOKS if p.name == name)
        saved = {k: os.environ.get(k) for k in ("MPLBACKEND", "SYNTH_NOTEBOOK_FAST")}
        os.environ.pop("MPLBACKEND", None)  # the kernel picks its own: inline
        os.environ["SYNTH_NOTEBOOK_FAST"] = "1"  # paper_experiments' tuning budgets, short
        try:
            folder = self.factory.mktemp(path.stem)
            assert ROOT not in folder.resolve().parents
            copy = shutil.copy(path, folder / path.name)
            book = nbformat.read(copy, as_version=4)
            start = time.perf_counter()
            error = None
            try:
                NotebookClient(
                    book, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(folder)}}
                ).execute(cwd=str(folder))
            except Exception as exc:  # the test names the cell
                error = exc
            self[name] = (book, error, time.perf_counter() - start)
            print(f"{name}: {self[name][2]:.1f} s")
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        return self[name]


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    """The notebooks, each executed once when a test first asks for it (:class:`_Executed`)."""
    return _Executed(tmp_path_factory)


@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs_from_a_copy_shows_every_figure_and_its_conclusion(executed, name):
    book, error, _ = executed[name]
    assert error is None, str(error)[-2000:]
    code = _code(book)
    for i, cell in enumerate(code):
        outputs = cell.get("outputs", [])
        assert cell.get("execution_count"), f"cell {i} did not run"
        for out in outputs:
            assert out.get("output_type") != "error", out
        if PLOTS.search(cell.source):
            images = [o for o in outputs if "image/png" in o.get("data", {})]
            assert images, f"{name} cell {i} plots but shows no image:\n{cell.source[:300]}"
        for out in outputs:  # a Figure shown as its text repr: the backend did not display it
            assert not str(out.get("data", {}).get("text/plain", "")).startswith("{'"), out
    text = "\n".join(
        str(o.get("text", "")) + str(o.get("data", {}).get("text/plain", ""))
        for c in code
        for o in c.get("outputs", [])
    )
    for phrase in EXPECTED[name]:
        assert phrase in text, phrase
    last = code[-1]
    assert "assert" in last.source and last.get("execution_count") and last.get("outputs"), "the conclusion ran"
