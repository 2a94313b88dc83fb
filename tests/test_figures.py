"""Figures are the library's own (matplotlib Figure objects on their own canvas): it never picks a backend."""

from __future__ import annotations

import subprocess
import sys

from tests.conftest import EXAMPLE


def test_synth_leaves_matplotlibs_backend_as_it_was():
    """A notebook's backend (here svg, as a user might choose) stays after importing every module that
    draws and drawing figures of each kind; the PNGs are written all the same."""
    code = f"""
import matplotlib
matplotlib.use("svg")
import synth, synth.plots, synth.explore.figures, synth.manufacture.pdf
from synth.io import figure_png
ev = synth.evaluate(synth.load({str(EXAMPLE)!r}))
figures = ev.plot()
pngs = [figure_png(f) for f in figures.values()]
import matplotlib.pyplot as plt
print(matplotlib.get_backend(), len(pngs), all(p[:4] == b"\\x89PNG" for p in pngs), len(plt.get_fignums()))
"""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    backend, count, png, open_in_pyplot = run.stdout.split()
    assert backend == "svg" and int(count) >= 3 and png == "True"
    assert open_in_pyplot == "0"  # no figure left in pyplot's state
