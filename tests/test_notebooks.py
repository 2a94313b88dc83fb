"""Every notebook in notebooks/ runs top to bottom on a fresh kernel without an error (committed without outputs)."""

from __future__ import annotations

import pytest

from tests.conftest import ROOT

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


#: What each notebook must print (beyond running clean): its conclusions, so a silent change shows.
EXPECTED = {"paper_experiments.ipynb": ("phase lag passes 180 deg", "grid-tuned")}


def test_every_notebook_is_tested():
    assert {"paper_experiments.ipynb", "pareto_sweeps.ipynb", "parameter_influence.ipynb"} <= {
        p.name for p in NOTEBOOKS
    }


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes_clean(path, monkeypatch):
    import nbformat
    from nbclient import NotebookClient

    monkeypatch.setenv("SYNTH_NOTEBOOK_TUNE_BUDGET", "12")  # paper_experiments' grid tuning, short (default 100)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    book = nbformat.read(path, as_version=4)
    code = [c for c in book.cells if c.cell_type == "code"]
    assert code, "a notebook without code"
    assert not any(c.get("outputs") or c.get("execution_count") for c in code), "committed with outputs"
    NotebookClient(
        book, timeout=600, kernel_name="python3", allow_errors=False, resources={"metadata": {"path": str(path.parent)}}
    ).execute()
    for cell in code:
        for out in cell.get("outputs", []):
            assert out.get("output_type") != "error", out
            assert "Traceback" not in str(out.get("text", "")), out["text"]
    text = "\n".join(
        str(o.get("text", "")) + str(o.get("data", {}).get("text/plain", ""))
        for c in code
        for o in c.get("outputs", [])
    )
    for phrase in EXPECTED.get(path.name, ()):
        assert phrase in text, phrase
