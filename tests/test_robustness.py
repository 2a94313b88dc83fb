"""Kills leave complete results; fuzzed problem files never end in a traceback."""

from __future__ import annotations

import json
import random
import signal
import tomllib
from pathlib import Path

import pytest
import tomli_w

from synth.cli import main
from tests.conftest import EXAMPLE, PROBLEMS, Forks

#: Where a run is killed (SIGKILL, from inside, so the point is exact): after its first staged file,
#: with every file staged just before the swap, and after the swap before the old result is cleaned up.
KILL_POINTS = {"staging": "old", "before_swap": "old", "after_swap": "new"}

_KILLER = """
import os, signal, sys
import synth.io.folder as folder
point = sys.argv.pop(1)
die = lambda *a, **k: os.kill(os.getpid(), signal.SIGKILL)
if point == "staging":
    write, count = folder.atomic_write_bytes, []
    def staged(*a, **k):
        if count:
            die()
        count.append(1)
        return write(*a, **k)
    folder.atomic_write_bytes = staged
elif point == "before_swap":
    folder._write_marker = die
elif point == "after_swap":
    exchange = folder._exchange
    folder._exchange = lambda a, b: (exchange(a, b), die())
from synth.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.fixture(scope="module")
def forks():
    """Where the killed runs start: each a process of its own, forked from one that imported synth's command line
    and what solve and simulate use (:class:`tests.conftest.Forks`), so that each does not import them again."""
    forks = Forks("synth.io.folder", "synth.cli", "synth.optimise.solve", "synth.dynamics.simulate", "pandas")
    yield forks
    forks.close()


def _killed(forks, point, args, cwd) -> int:
    """Run synth ``args`` killed at ``point`` (one of :data:`KILL_POINTS`); its return code."""
    return forks.run(_KILLER, point, *args, cwd=cwd).returncode


def _fingerprint(folder: Path, read) -> tuple:
    """What a complete result of one run looks like: its file names and what it computed."""
    names = frozenset(p.name for p in folder.iterdir())
    return names, read(folder)


def _run(args) -> int:
    """One complete run of synth ``args``, in-process (only the killed runs need a process of their own)."""
    return main([str(a) for a in args])


def _killed_runs(forks, tmp_path, args_old, args_new, out, read, code, sub=None):
    """Run old to completion (exit ``code``), then kill new at each of :data:`KILL_POINTS`: each time the
    command's folder (``out`` or ``out/sub``) is exactly the complete result the point leaves (the old
    one before the swap, the new one after it); a final rerun gives the new result and leaves no
    temporary file. The complete runs are in-process; the killed ones are real processes (SIGKILL, :func:`forks`)."""
    assert _run(args_old) == code
    folder = out / sub if sub else out
    old = _fingerprint(folder, read)
    probe = tmp_path / "probe"
    assert _run([probe if a == out else a for a in args_new]) == code
    new = _fingerprint(probe / sub if sub else probe, read)
    assert new != old
    for point, expected in KILL_POINTS.items():
        assert _killed(forks, point, args_new, tmp_path) == -signal.SIGKILL, point
        state = _fingerprint(folder, read)
        assert state == {"old": old, "new": new}[expected], (point, state)
        if expected == "new":  # back to the old result for the next point
            assert _run(args_old) == code
            assert _fingerprint(folder, read) == old
    assert _run(args_new) == code
    assert _fingerprint(folder, read) == new
    leftovers = [
        p for p in out.parent.rglob("*") if "synth-stage" in p.name or "synth-tmp" in p.name or "synth-old" in p.name
    ]
    assert not leftovers, leftovers


def test_kill_9_during_solve_leaves_the_previous_or_the_new_result(forks, tmp_path):
    data = tomllib.loads((PROBLEMS / "liu2018.toml").read_text())
    data["solver"]["multistart"] = 4
    (tmp_path / "old.toml").write_text(tomli_w.dumps(data))
    data["objective"]["spring_energy_max"] = "36 J"
    (tmp_path / "new.toml").write_text(tomli_w.dumps(data))
    out = tmp_path / "out"

    def read(folder):
        sol = json.loads((folder / "solve.json").read_text())
        spec = json.loads((folder / "solution.json").read_text())
        return round(sol["design"]["k"], 6), spec["objective"]["spring_energy_max"]

    _killed_runs(
        forks,
        tmp_path,
        ["solve", tmp_path / "old.toml", "--out", out, "--no-plots"],
        ["solve", tmp_path / "new.toml", "--out", out, "--no-plots"],
        out,
        read,
        0,
    )


def test_kill_9_during_simulate_leaves_the_previous_or_the_new_result(forks, tmp_path):
    data = tomllib.loads(EXAMPLE.read_text())
    data["scenarios"] = [s for s in data["scenarios"] if s["name"] in ("fixed_end", "step_2mm")]
    for s in data["scenarios"]:
        s["duration"] = "2 s"
    (tmp_path / "old.toml").write_text(tomli_w.dumps(data))
    for s in data["scenarios"]:
        s["duration"] = "2.5 s"
    (tmp_path / "new.toml").write_text(tomli_w.dumps(data))
    out = tmp_path / "out"

    def read(folder):
        sim = json.loads((folder / "simulation.json").read_text())
        return tuple(
            sorted(
                (s["name"], json.loads((folder / f"{s['name']}.json").read_text())["duration"])
                for s in sim["scenarios"]
            )
        )

    _killed_runs(
        forks,
        tmp_path,
        ["simulate", tmp_path / "old.toml", "--out", out, "--no-plots"],
        ["simulate", tmp_path / "new.toml", "--out", out, "--no-plots"],
        out,
        read,
        0,  # step_2mm reaches the torque limit: a warning under the example's limits = "warn"
        sub="simulation",
    )


# -- fuzzing ---------------------------------------------------------------------------------------

POOL = [
    float("nan"),
    float("inf"),
    -float("inf"),
    -1,
    0,
    1,
    2**62,
    -(2**62),
    1e300,
    -1e-300,
    0.5,
    "",
    "abc",
    "1e999 mm",
    "9**9**9 mm",
    "nan mm",
    "1 ns",
    "1e-300 N*m/deg",
    "100 N",
    "0 mm",
    "-5 mm",
    "15 deg",
    "1/0 mm",
    "(((((mm",
    "2 N*m/deg",
    "1 kg",
    "1 s",
    "1 Hz",
    [],
    [1, 2],
    [float("nan")],
    ["1 mm", "x"],
    {},
    {"min": "1 mm"},
    {"x": 1},
    True,
    False,
    "x" * 300,
    "\n",
    "../../x",
    "/abs/path",
    "\u00e9\u00e8",
    "1e+32 mm",
    "1 mm\n",
    "smooth",
    "stick_slip",
    "force_error",
    "max",
]


def _mutate(data: dict, rng: random.Random) -> dict:
    data = json.loads(json.dumps(data))
    for _ in range(rng.randint(1, 3)):
        section = rng.choice(list(data))
        table = data[section]
        if isinstance(table, list):
            if not table:
                continue
            table = rng.choice(table)
        roll = rng.random()
        if not isinstance(table, dict) or roll < 0.05:
            data[section] = rng.choice(POOL)
        elif roll < 0.15 and table:
            table.pop(rng.choice(list(table)))
        elif roll < 0.22:
            table[rng.choice(["strok", "e_mx", "x", "k", "name"])] = rng.choice(POOL)
        elif table:
            table[rng.choice(list(table))] = rng.choice(POOL)
    return data


def test_fuzzed_problem_files_never_end_in_a_traceback(tmp_path, capsys):
    """600 seeded mutations of the example (values from a pool of bad and absurd ones, keys dropped or
    misspelt, sections replaced), as TOML and as JSON: exit codes 0-4 only, one line on stderr for
    errors, no traceback, and --json always exactly one object."""
    base = tomllib.loads(EXAMPLE.read_text())
    rng = random.Random(2026)
    codes = {}
    out = tmp_path / "out"
    for i in range(600):
        data = _mutate(base, rng)
        if i % 2:
            path = tmp_path / f"f{i}.json"
            path.write_text(json.dumps(data))  # NaN and Infinity as JSON literals
        else:
            try:
                text = tomli_w.dumps(data)
            except (TypeError, ValueError):
                continue
            path = tmp_path / f"f{i}.toml"
            path.write_text(text)
        code = main(["evaluate", str(path), "--json", "--out", str(out)])
        cap = capsys.readouterr()
        assert code in (0, 1, 2, 3, 4), (i, code, cap.err)
        assert "Traceback" not in cap.err and "internal error" not in cap.err, (i, cap.err)
        obj = json.loads(cap.out)  # exactly one object
        assert isinstance(obj, dict)
        if code == 2:
            assert len(cap.err.strip().splitlines()) == 1 and obj["error"]["exit_code"] == 2
        codes[code] = codes.get(code, 0) + 1
        path.unlink()
    assert sum(codes.values()) >= 500
    assert codes.get(2, 0) > 200 and codes.get(0, 0) + codes.get(1, 0) > 20, codes  # both kinds were reached
