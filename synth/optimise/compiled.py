"""Compiled NLP libraries, cached on disk by the structure of the program.

Building the NLP graph and its exact derivatives takes a few hundred milliseconds; compiling them
to C takes seconds. Both are done once per *structure*: the generated C is compiled through
:func:`synth.jit.compile_library` (private cache, no shell, named by a hash of the source), and a
small JSON record names the library and the rows of the program under a key that can be computed
without building the graph. A later process (or a sweep worker) with a program of the same
structure loads the library and the record, and builds nothing.

The key covers: the source of every module the graph is built from (:mod:`synth.model`,
:mod:`synth.requirements`, the NLP builder and the variables), the CasADi version, the compiler
and its flags, the structure (spring count, objective, the requirements present, phi fixed or free)
and the sample fractions. Every number of the problem is a parameter of the NLP, so one library
serves all problems of a structure. Only programs of the default registry are looked up by key; a
program of another registry builds its graph, and finds its library by the hash of the generated
source. ``SYNTH_JIT=0`` turns compilation off (CasADi's virtual machine then evaluates the NLP).
"""

from __future__ import annotations

import functools
import hashlib
import json
import re
from pathlib import Path

import casadi as ca

from synth.cache import private_folder, write_private
from synth.jit import cache_dir, compile_library, compiler, enabled, trusted
from synth.requirements import DEFAULT

#: Compiler flags of the NLP library: -O0 compiles in about a fifth of the time of -O1 and solves as
#: fast (IPOPT's own work, not the function evaluations, dominates a solve of this size).
FLAGS = ("-O0", "-shared", "-fPIC")
#: Format of the JSON record; part of the key.
RECORD_VERSION = 2


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """A hash of the source files the NLP graph is built from."""
    root = Path(__file__).resolve().parents[1]
    files = sorted((root / "model").glob("*.py")) + [
        root / "requirements.py",
        root / "optimise" / "nlp.py",
        root / "optimise" / "variables.py",
        root / "problem" / "schema.py",
    ]
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def _key(program) -> str | None:

    if program.registry is not DEFAULT:
        return None
    cc = compiler()
    if cc is None:
        return None
    data = {
        "record": RECORD_VERSION,
        "code": code_fingerprint(),
        "casadi": ca.__version__,  # type: ignore[attr-defined]  # casadi's stub omits __version__
        "cc": cc,
        "flags": FLAGS,
        "structure": list(program.structure),
        "stroke": [float(s).hex() for s in program.stroke_fractions],
        "window": [float(s).hex() for s in program.window_fractions],
    }
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:32]


def _record_path(key: str) -> Path:
    """The record's path in ``<cache root>/jit/nlp`` (a private folder, see :func:`synth.cache.cache_root`);
    OSError when there is no usable cache."""

    return private_folder(cache_dir(), "nlp") / f"{key}.json"


def load(program):
    """(library path, record) of a program's structure from the cache, or None."""
    if not enabled():
        return None
    try:
        key = _key(program)
        if key is None:
            return None
        path = _record_path(key)
        if not path.is_file():
            return None
        record = json.loads(path.read_text())
        name = record["library"]
        if not isinstance(name, str) or not re.fullmatch(r"lsm_nlp-[0-9a-f]{20}\.so", name) or record.get("key") != key:
            return None
        library = path.parent.parent / name

        if not trusted(library):  # a library is loaded only from the private cache, as compiled
            return None
        return library, record
    except (OSError, ValueError, KeyError, TypeError):  # TypeError: a record that is not an object
        return None


def store(program):
    """Compile a program's functions (its graph is built) and record them: (library path, None), or
    None when no compiler works."""
    if not enabled():
        return None

    library = compile_library("lsm_nlp", program.library_functions(), FLAGS)
    if library is None:
        return None
    key = _key(program)
    if key is not None:
        record = {
            "key": key,
            "library": library.name,
            "rows": [[r.name, r.q, r.side, r.entry] for r in program.rows],
            "requirement_rows": {k: list(v) for k, v in program.requirement_rows.items()},
            "bound_requirements": program.bound_requirements,
        }
        try:
            write_private(_record_path(key), json.dumps(record))
        except OSError:  # no usable cache, or it cannot be written
            pass
    return library, None
