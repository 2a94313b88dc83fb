"""synth.examples: the shipped problems as package data, from any folder, a built wheel and a zip install."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

import synth
import synth.examples
from synth.cli import main
from tests.conftest import PROBLEMS, ROOT

PACKAGE_DATA = ROOT / "synth" / "examples" / "problems"


def _digests(folder: Path) -> dict:
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and "__pycache__" not in p.parts
    }


def test_problems_folder_is_the_package_data():
    """One source of truth: the README's problems/ holds exactly the package's files (it links to them)."""
    shipped = _digests(PACKAGE_DATA)
    assert shipped == _digests(PROBLEMS), "problems/ and synth/examples/problems/ differ: problems/ must link there"
    assert set(shipped) == set(synth.examples.files())
    assert {"liu2018.toml", "liu2018_fig27.csv", "catalogues/example_springs.csv"} <= set(shipped)


def test_names_path_and_load_from_another_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing depends on the working folder
    names = synth.examples.names()
    assert names == sorted(p.stem for p in PACKAGE_DATA.glob("*.toml")) and "liu2018" in names
    path = synth.examples.path("liu2018")
    assert path.is_file() and path.is_absolute() and path.read_bytes() == (PROBLEMS / "liu2018.toml").read_bytes()
    assert synth.examples.path("liu2018.toml") == path
    assert (
        synth.examples.path("catalogues/example_springs.csv").read_bytes()
        == (PROBLEMS / "catalogues" / "example_springs.csv").read_bytes()
    )
    problem = synth.examples.load("liu2018")
    repository = synth.load(PROBLEMS / "liu2018.toml")
    assert problem.replace(path=repository.path) == repository  # the same Problem as from the repository's file
    assert synth.examples.load("liu2018_example").design is not None
    assert synth.examples is synth.__getattribute__("examples") and "examples" in synth.__all__


@pytest.mark.parametrize(
    ("name", "hint"), [("liu2081", "did you mean 'liu2018'?"), ("liu2018_phy", "did you mean 'liu2018_phi'?")]
)
def test_unknown_name_says_what_is_shipped_and_the_closest(name, hint):
    with pytest.raises(synth.ProblemError) as err:
        synth.examples.load(name)
    message = str(err.value)
    assert hint in message and "liu2018_example" in message and "\n" not in message


def test_a_data_file_is_not_a_problem():
    with pytest.raises(synth.ProblemError, match="liu2018_fig27.csv"):
        synth.examples.load("liu2018_fig27.csv")
    with pytest.raises(synth.ProblemError, match="a string"):
        synth.examples.path(None)


def test_cli_reads_the_package_path(tmp_path, monkeypatch, capsys):
    """The path is a real file the command line reads (here from a folder with no problems/ in it)."""
    monkeypatch.chdir(tmp_path)
    path = synth.examples.path("liu2018_example")
    assert main(["evaluate", str(path), "--out", str(tmp_path / "out"), "--no-plots", "--quiet"]) == 0


def test_relative_paths_resolve_in_the_package_folder(tmp_path, monkeypatch):
    """A problem loaded from the package finds its neighbours: the data files sit beside it in a real folder."""
    monkeypatch.chdir(tmp_path)
    folder = synth.examples.path("liu2018").parent
    assert folder == synth.examples.folder()
    assert (folder / "liu2018_fig27.csv").is_file() and (folder / "catalogues" / "example_springs.csv").is_file()


CHECK = """
import sys, synth, synth.examples
from pathlib import Path
where = Path(synth.examples.__file__).resolve()
assert str(where).startswith(sys.argv[1]), (where, sys.argv[1])   # the installed copy, not the repository
problem = synth.examples.load("liu2018")
path = synth.examples.path("liu2018")
assert path.is_file() and synth.load(path) == problem
assert (path.parent / "liu2018_fig27.csv").is_file() and (path.parent / "catalogues" / "example_springs.csv").is_file()
print(problem.name, ",".join(synth.examples.names()), path)
"""


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """The wheel pip builds from a copy of the sources (the repository is left untouched)."""
    import setuptools

    work = tmp_path_factory.mktemp("wheel")
    source = work / "src"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    shutil.copytree(ROOT / "synth", source / "synth", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    # the build-system asks setuptools>=77 (the PEP 639 license string); an older one in the venv builds isolated
    isolation = [] if int(setuptools.__version__.split(".")[0]) < 77 else ["--no-build-isolation"]
    start = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", *isolation, str(source), "-w", str(work / "dist")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    (built,) = (work / "dist").glob("synth-*.whl")
    print(f"wheel built in {time.perf_counter() - start:.1f} s")
    return built


def _run_outside(tmp_path, where: Path, prefix: str):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MPLBACKEND")}
    env["PYTHONPATH"] = str(where)
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    run = subprocess.run(
        [sys.executable, "-c", CHECK, prefix], capture_output=True, text=True, cwd=cwd, env=env, timeout=120
    )
    assert run.returncode == 0, run.stdout + run.stderr
    name, names, path = run.stdout.split()
    assert name == "liu2018" and names.split(",") == synth.examples.names()
    return Path(path)


def test_wheel_ships_the_problems(wheel):
    with zipfile.ZipFile(wheel) as z:
        inside = {n.removeprefix("synth/examples/problems/") for n in z.namelist() if "examples/problems/" in n}
    assert inside == set(synth.examples.files())


def test_load_from_the_installed_wheel_outside_the_repository(wheel, tmp_path):
    """The wheel installed by pip into a fresh venv (no synth but the wheel's; the dependencies come from this
    venv's site-packages through a .pth line, without a network), used from a folder outside the repo."""
    import sysconfig

    fresh = tmp_path / "fresh"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(fresh)], check=True, timeout=120)
    python = fresh / "bin" / "python"
    run = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps", "--no-index", str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    site = Path(
        subprocess.run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    )
    assert (site / "synth" / "examples" / "problems" / "liu2018.toml").is_file()  # installed, not linked
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MPLBACKEND")}
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    out = subprocess.run(
        [str(python), "-c", CHECK, str(site.resolve())], capture_output=True, text=True, cwd=cwd, env=env, timeout=120
    )
    assert out.returncode == 0, out.stdout + out.stderr
    name, names, path = out.stdout.split()
    assert name == "liu2018" and names.split(",") == synth.examples.names()
    assert path.startswith(str(site.resolve()))  # the installed copy, not the repository's


def test_load_from_a_zip_install(wheel, tmp_path):
    """Imported from the zipped wheel itself (zipimport): the files are extracted to a real folder."""
    path = _run_outside(tmp_path, wheel, str(wheel.resolve()))
    assert not str(path).startswith(str(wheel)) and "synth-examples-" in str(path)


def test_an_overlong_name_is_cut_in_the_one_line_error():
    import synth.examples

    with pytest.raises(synth.ProblemError) as info:
        synth.examples.path("x" * 10_000)
    assert len(str(info.value)) < 600 and "x" * 80 in str(info.value)
