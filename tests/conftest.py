"""Shared fixtures and problem factories."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

# property tests draw the same examples on every run (reproducible CI), no example database
settings.register_profile("synth", derandomize=True, database=None)
settings.load_profile("synth")

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
EXAMPLE = PROBLEMS / "liu2018_example.toml"


@pytest.fixture(scope="session")
def example():
    from synth.problem import load_problem

    return load_problem(EXAMPLE)


#: liu2018.toml's [envelope] and [torsion_bar], for problem texts written in the tests.
LIU2018_ENVELOPE = """[envelope]
reel_radius = "100 mm"
torsion_bar_length_max = "400 mm"
e_max = "100 mm"
r_min = "30 mm"
hinge_gap_min = "20 mm"

[torsion_bar]
material = "liu2018"
"""

#: A hand design of the cam LSM on liu2018_cam's requirements: the closed-form lift (FE = 0 by construction; its
#: stiffness is 0, so it fails the stiffness bound), cheap to evaluate and export, as problem-file values.
CAM_HAND = {
    "cam.base_radius": "60 mm",
    "cam.roller_radius": "10 mm",
    "cam.follower_rate": "20 N/mm",
    "cam.follower_preload": "30 mm",
    "cam.profile": "closed_form",
    "design.T_prime": "2.52 N*m/deg",
    "design.d": "9.4 mm",
    "design.L_tor": "400 mm",
}


def run_cli(*args, cwd=None):
    """Run ``python -m synth`` in a subprocess; returns CompletedProcess (text)."""
    return subprocess.run(
        [sys.executable, "-m", "synth", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=600
    )


#: The process of :class:`Forks`: imports the modules named on its command line, says whether python-control is
#: among what they imported, then forks a child for each job read on stdin (JSON: code, argv, cwd, stdout, stderr)
#: and writes the child's exit status (as subprocess gives it: -9 for a SIGKILL) on stdout.
_FORKS = r"""
import json, os, signal, sys
for name in sys.argv[1:]:
    __import__(name)
print("control" in sys.modules, flush=True)
for line in sys.stdin:
    job = json.loads(line)
    pid = os.fork()
    if pid == 0:
        status = 1
        try:
            signal.alarm(600)
            os.chdir(job["cwd"])
            for fd, path in ((0, os.devnull), (1, job["stdout"]), (2, job["stderr"])):
                os.dup2(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC if fd else os.O_RDONLY, 0o600), fd)
            sys.argv = ["-c", *job["argv"]]
            try:
                exec(compile(job["code"], "<string>", "exec"), {"__name__": "__main__"})
                status = 0
            except SystemExit as exc:
                status = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
            except BaseException:
                import traceback
                traceback.print_exc()
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(status)
    print(os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), flush=True)
"""


class Forks:
    """Runs of ``python -c CODE ARGS``, each a process of its own (a kill -9 kills it alone, it writes and exits as
    any), forked from one process that imported ``modules`` once: without the seconds of imports of each start.
    ``control``: whether those imports took python-control in (a run that must not import it can tell)."""

    def __init__(self, *modules, env=None):
        self._proc = subprocess.Popen(
            [sys.executable, "-c", _FORKS, *modules], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env
        )
        self.control = self._proc.stdout.readline().strip() == "True"

    def run(self, code, *args, cwd) -> subprocess.CompletedProcess:
        import json  # lazy: only the tests of kills and of the memo use Forks
        import tempfile  # lazy: as above

        with tempfile.TemporaryDirectory() as folder:
            out, err = Path(folder) / "out", Path(folder) / "err"
            job = {"code": code, "argv": [str(a) for a in args], "cwd": str(cwd), "stdout": str(out)}
            self._proc.stdin.write(json.dumps({**job, "stderr": str(err)}) + "\n")
            self._proc.stdin.flush()
            status = int(self._proc.stdout.readline())
            return subprocess.CompletedProcess(args, status, out.read_text(), err.read_text())

    def close(self):
        self._proc.stdin.close()
        self._proc.wait(timeout=60)


def write_problem(tmp_path, text, name="p.toml"):
    path = Path(tmp_path) / name
    path.write_text(text, encoding="utf-8")
    return path


def example_text(**replace):
    """The shipped example's text with lines replaced: key 'section.key' -> new line (None drops it)."""
    lines = EXAMPLE.read_text().splitlines()
    out, section = [], None
    for line in lines:
        s = line.strip()
        if s.startswith("["):
            section = s.split("]")[0].strip("[")
        key = s.split("=")[0].strip() if "=" in s and not s.startswith("#") else None
        full = f"{section}.{key}" if key else None
        if full in replace:
            if replace[full] is not None:
                out.append(replace.pop(full))
            else:
                replace.pop(full)
            continue
        out.append(line)
    assert not replace, f"keys not found: {replace}"
    return "\n".join(out) + "\n"


DEG = math.pi / 180


@pytest.fixture()
def refusing_dask(monkeypatch):
    """Stand-ins for dask and distributed whose Client refuses the connection at once (no cluster, no
    timeout): a sweep on a scheduler fails as one that cannot be reached does."""
    import types

    class Client:
        def __init__(self, address, timeout=None):
            raise OSError(f"Timed out trying to connect to {address}")

    fake_dask = types.ModuleType("dask")
    fake_dask.config = types.SimpleNamespace(set=lambda *a, **k: __import__("contextlib").nullcontext())
    fake_distributed = types.ModuleType("distributed")
    fake_distributed.Client = Client
    monkeypatch.setitem(sys.modules, "dask", fake_dask)
    monkeypatch.setitem(sys.modules, "distributed", fake_distributed)


def without_loop(problem):
    """The problem without the model loop's requirements (crossover, margins, settling time): the
    mechanism alone, as before the loop was part of the synthesis (synth.loop)."""
    ver = dataclasses.replace(
        problem.verification, bandwidth_min=None, gain_margin_min=None, phase_margin_min=None, settling_time_max=None
    )
    return problem.replace(verification=ver)


@pytest.fixture(scope="session")
def cam_solved(tmp_path_factory):
    """liu2018_cam.toml solved once per test process through the command line (in process): its folder (solve.json,
    solution.json, cam_profile.csv, ..). Tests that write beside it use their own subfolder names."""
    import contextlib  # lazy: only the cam's tests use these fixtures
    import io  # lazy: as above

    from synth.cli import main  # lazy: as above

    root = tmp_path_factory.mktemp("cam_shared") / "liu2018_cam"
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["solve", str(PROBLEMS / "liu2018_cam.toml"), "--out", str(root), "--quiet"]) == 0
    return root


@pytest.fixture(scope="session")
def cam_exported(cam_solved):
    """The shared cam solution (:func:`cam_solved`) exported once through the command line (in process): (folder,
    exit code, stderr); the export in ``<folder>/export``."""
    import contextlib  # lazy: only the cam's tests use these fixtures
    import io  # lazy: as above

    from synth.cli import main  # lazy: as above

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["export", str(cam_solved / "solution.json"), "--out", str(cam_solved)])
    return cam_solved, code, err.getvalue()
