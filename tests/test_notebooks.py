"""Every notebook in notebooks/ runs top to bottom on a fresh kernel without an error (committed without outputs)."""

from __future__ import annotations

import pytest

from tests.conftest import ROOT

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes_clean(path):
    nbformat = pytest.importorskip("nbformat")
    from nbclient import NotebookClient

    book = nbformat.read(path, as_version=4)
    code = [c for c in book.cells if c.cell_type == "code"]
    assert code, "a notebook without code"
    assert not any(c.get("outputs") or c.get("execution_count") for c in code), "committed with outputs"
    NotebookClient(book, timeout=600, kernel_name="python3", allow_errors=False,
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    for cell in code:
        for out in cell.get("outputs", []):
            assert out.get("output_type") != "error", out
            assert "Traceback" not in str(out.get("text", "")), out["text"]
