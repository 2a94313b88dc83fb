"""Compiled CasADi functions, safely: C code generated and compiled in a private cache, no shell.

CasADi's own JIT ("shell" compiler) runs ``sh -c`` on a command line holding the working
directory's name and leaves ``jit_tmp*`` files there. Here the C source is generated into a private
temporary folder, compiled with an argument list (``subprocess.run([cc, ...])``, never a shell)
inside the cache folder, published atomically as ``<name>-<hash>.so`` and loaded with
``casadi.external``. The hash covers the generated source, the compiler and its flags, so a later
run with the same function loads the library without compiling. Nothing is written to the working
directory, even after a kill (a stale temporary folder in the cache is removed by a later run).

Cache root (:func:`cache_root`, the one rule for every cache of synth: compiled libraries, the NLP
records, the unit memo): ``$SYNTH_CACHE_DIR``, else ``$XDG_CACHE_HOME/synth`` or ``~/.cache/synth``. It
is used only when it is a folder of this user that nobody else can write; a missing root is made (mode
0700) only inside a parent folder that exists and is such a folder, and no other folder is ever made.
When the root cannot be used, synth runs without a cache (CasADi's virtual machine, no memo) after one
note on stderr. ``SYNTH_JIT=0`` turns compilation off where it is optional (the NLP, the dense re-check).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import stat
import subprocess
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from synth.cache import cache_root, private_folder

if TYPE_CHECKING:  # imported where it is used: the cache root is asked for without CasADi
    import casadi as ca

FLAGS = ("-O2", "-shared", "-fPIC")
#: Seconds a compilation may take before the VM is used instead.
TIMEOUT = 600


def enabled() -> bool:
    """Optional compilation is on unless ``SYNTH_JIT`` is ``0``, ``no``, ``off`` or ``false``."""
    return os.environ.get("SYNTH_JIT", "1").strip().lower() not in ("0", "no", "false", "off")


def cache_dir() -> Path:
    """The private cache folder of compiled functions (``<cache root>/jit``, made on first use, mode
    0700). Raises OSError when there is no usable one (see :func:`cache_root`)."""
    root = cache_root()
    if root is None:
        raise FileNotFoundError("no usable cache folder")
    return private_folder(root, "jit")


def compiler() -> str | None:
    """The C compiler to use (``$CC`` if it names one on PATH, else gcc or cc), or None."""
    for name in (os.environ.get("CC"), "gcc", "cc"):
        if name:
            found = shutil.which(name)
            if found:
                return found
    return None


def _clean_stale(folder: Path, age_s: float = 3600.0):
    now = time.time()
    for entry in folder.glob("tmp-*"):
        try:
            if now - entry.stat().st_mtime > age_s:
                shutil.rmtree(entry, ignore_errors=True)
        except OSError:
            pass


def compile_library(name: str, functions, flags=FLAGS, options: dict | None = None) -> Path | None:
    """Generate C for ``functions`` (CasADi Functions) into one source, compile it to a shared
    library in the cache (no shell) and return its path, or None when no compiler works.

    The library is named ``<name>-<hash>.so``; the hash covers the generated source, the compiler,
    its flags and the CasADi version, so an existing library is reused without compiling.
    """

    cc = compiler()
    if cc is None:
        return None
    try:
        cache = cache_dir()
    except OSError:
        return None
    _clean_stale(cache)
    work = Path(tempfile.mkdtemp(prefix="tmp-", dir=cache))
    try:
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False, **(options or {})})
        for f in functions:
            gen.add(f)
        source = Path(gen.generate(str(work) + os.sep))
        version = ca.__version__  # type: ignore[attr-defined]  # casadi's stub omits __version__ (set at runtime)
        digest = hashlib.sha256(source.read_bytes() + "\0".join([cc, *flags, version]).encode()).hexdigest()
        library = cache / f"{name}-{digest[:20]}.so"
        if library.exists() and not trusted(library):
            _discard(library)  # not ours alone, or not what was compiled: compiled again
        if not library.exists():
            out = work / "lib.so"
            proc = subprocess.run(
                [cc, *flags, "-o", str(out), str(source)], cwd=work, capture_output=True, timeout=TIMEOUT, check=False
            )
            if proc.returncode != 0 or not out.exists():
                return None
            (work / "lib.sha256").write_text(_content_digest(out))
            os.replace(work / "lib.sha256", _sidecar(library))
            os.replace(out, library)
        return library
    except (OSError, RuntimeError, subprocess.SubprocessError):
        return None
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _sidecar(library: Path) -> Path:
    return library.with_name(library.name + ".sha256")


def _content_digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _discard(library: Path) -> None:
    for p in (library, _sidecar(library)):
        try:
            p.unlink()
        except OSError:
            pass


def _private_file(path: Path) -> bool:
    try:
        st = os.lstat(path)
    except OSError:
        return False
    return stat.S_ISREG(st.st_mode) and st.st_uid == os.getuid() and not st.st_mode & 0o022


def trusted(library) -> bool:
    """True when a library may be loaded: a regular file directly in the private cache folder, the user's
    own and writable by nobody else, whose content is what synth compiled (the digest written beside it
    when it was published): a truncated, replaced or foreign file is never loaded."""
    library = Path(library)
    try:
        cache = cache_dir()
    except OSError:
        return False
    if Path(os.path.realpath(library)).parent != Path(os.path.realpath(cache)):
        return False
    sidecar = _sidecar(library)
    if not (_private_file(library) and _private_file(sidecar)):
        return False
    try:
        return sidecar.read_text().strip() == _content_digest(library)
    except OSError:
        return False


def compiled(f: ca.Function, flags=FLAGS) -> ca.Function | None:
    """``f`` compiled to C and loaded from the cache, or None when no compiler works.

    Raises nothing on a compiler failure: the caller keeps CasADi's virtual machine.
    """

    library = compile_library(f.name(), [f], flags)
    if library is None:
        return None
    try:
        loaded = ca.external(f.name(), str(library))
    except RuntimeError:
        _discard(library)
        return None
    if (loaded.n_in(), loaded.n_out()) != (f.n_in(), f.n_out()) or any(
        loaded.sparsity_in(i).shape != f.sparsity_in(i).shape for i in range(f.n_in())
    ):
        return None  # not the function asked for: the virtual machine runs it
    return loaded


def mapped(f: ca.Function, n: int) -> ca.Function:
    """``f`` mapped over ``n`` columns, its body compiled when compilation is on and works."""
    base = compiled(f) if enabled() and n > 1 else None
    return (base if base is not None else f).map(n)


def call_buffered(F: ca.Function, args) -> list:
    """Evaluate ``F`` on numpy arrays through a FunctionBuffer (numpy memory in and out, no DM
    conversion); an argument with fewer columns than the input is repeated across them (a mapped
    function's constant inputs). Returns one Fortran-ordered array per output."""

    if not hasattr(F, "buffer"):
        return [
            np.asarray(v, float).reshape(F.size1_out(i), F.size2_out(i))
            for i, v in enumerate(F.call([np.asarray(a, float) for a in args]))
        ]
    buf, run = F.buffer()
    keep = []
    for i, a in enumerate(args):
        a = np.asarray(a, float)
        a = a.reshape(F.size1_in(i), -1) if a.size != F.nnz_in(i) else a.reshape(F.size1_in(i), F.size2_in(i))
        a = np.asfortranarray(np.broadcast_to(a, (F.size1_in(i), F.size2_in(i)))).reshape(-1, order="F")
        keep.append(a)
        buf.set_arg(i, a.data)  # type: ignore[call-arg]  # the stub's size: the SWIG typemap takes it from the buffer
    outs = [np.empty((F.size1_out(i), F.size2_out(i)), order="F") for i in range(F.n_out())]
    for i, o in enumerate(outs):
        buf.set_res(i, o.reshape(-1, order="F").data)  # type: ignore[call-arg]  # as set_arg
    run()
    return outs
