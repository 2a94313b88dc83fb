"""Writing results: atomic files and output folders that never overwrite a user's own work."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from synth.errors import ProblemError

#: A file synth puts in each results folder it makes; a folder without it is the user's.
MARKER = ".synth-results"


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    """Write text (UTF-8) atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path, obj) -> Path:
    """Write an object as indented JSON atomically."""
    return atomic_write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def save_figure(fig, path) -> Path:
    """Save a matplotlib figure as PNG atomically and close it."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def prepare_output_dir(path, force: bool = False) -> Path:
    """Make (or reuse) a results folder.

    A folder that exists, is not empty and was not made by synth (no marker file) is the
    user's: it is refused with a ProblemError unless ``force``.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ProblemError("<command line>", "--out", "a folder for the results", f"the file {path}")
    if path.is_dir() and any(path.iterdir()) and not (path / MARKER).exists() and not force:
        raise ProblemError("<command line>", "--out",
                           "an empty folder or one synth made (pass --force to write into it anyway)",
                           f"{path}, which holds files synth did not write")
    path.mkdir(parents=True, exist_ok=True)
    (path / MARKER).touch()
    return path
