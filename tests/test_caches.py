"""Caches and the sweep journal under attack (issue 15, third round: findings 3 and 8).

Finding 3: no cache outside synth's private cache is used (pint's pickles are never loaded), and a
cache root that cannot be used (a missing parent, a folder others can write) is not made: synth runs
without a cache after one note. Finding 8: the sweep journal's lines are sealed with a key of that
journal alone (HMAC-SHA256); a line re-sealed with a public hash, a forged anchor or a key file that is
not the user's alone is never trusted: the point is computed again.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import shutil
import subprocess
import sys

import pandas as pd
import pytest

from synth.cli import main
from tests.conftest import EXAMPLE, PROBLEMS

# -- pint's disk cache: a planted pickle is never loaded ---------------------------------------------


class _Payload:
    """A pickle that, when loaded, writes ``marker`` (what an attacker's code would do)."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return exec, (f"open({self.marker!r}, 'w').write('ran')",)


@pytest.fixture(scope="module")
def pint_cache_names(tmp_path_factory):
    """The names of the files pint's disk cache uses for its default definitions (made by pint itself)."""
    import pint

    folder = tmp_path_factory.mktemp("pint-names")
    pint.UnitRegistry(cache_folder=folder)
    names = sorted(p.name for p in folder.glob("*.pickle"))
    assert names, "pint wrote no pickle: the plant below would test nothing"
    return folder, names


def _plant(pint_cache_names, folder, marker):
    """pint's cache files copied into ``folder``, each pickle replaced by a payload writing ``marker``."""
    source, names = pint_cache_names
    folder.mkdir(parents=True, exist_ok=True)
    for p in source.iterdir():
        shutil.copy2(p, folder / p.name)
    for name in names:
        (folder / name).write_bytes(pickle.dumps(_Payload(marker)))


def test_a_planted_pint_pickle_is_never_loaded_by_a_real_run(tmp_path, pint_cache_names):
    xdg, home, cache = tmp_path / "xdg", tmp_path / "home", tmp_path / "cache"
    cache.mkdir()  # a fresh private cache: no unit memo, so pint is imported and its registry made
    _plant(pint_cache_names, xdg / "pint", tmp_path / "ran-xdg")
    _plant(pint_cache_names, home / ".cache" / "pint", tmp_path / "ran-home")
    before = sorted(p.name for p in (xdg / "pint").iterdir())
    env = {
        **os.environ,
        "XDG_CACHE_HOME": str(xdg),
        "HOME": str(home),
        "SYNTH_CACHE_DIR": str(cache),
        "SYNTH_JIT": "0",
    }  # the VM: this test is about pint, not the compiler
    proc = subprocess.run(
        [sys.executable, "-m", "synth", "evaluate", str(EXAMPLE), "--out", str(tmp_path / "r"), "--json"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr  # the example's design passes every check
    json.loads(proc.stdout)
    assert (cache / "units.json").is_file(), "the unit memo was not written: pint may not have been used"
    assert not (tmp_path / "ran-xdg").exists() and not (tmp_path / "ran-home").exists()
    assert sorted(p.name for p in (xdg / "pint").iterdir()) == before  # and nothing written there
    assert not (xdg / "synth").exists() and not (home / ".cache" / "synth").exists()  # SYNTH_CACHE_DIR only


@pytest.fixture
def fresh_units(monkeypatch):
    """synth.units with its registry and memo made afresh in this test (and again after it)."""
    from synth import units

    def clear():
        units.registry.cache_clear()
        units._memo_path.cache_clear()
        units._memo.cache_clear()

    clear()
    yield units
    monkeypatch.undo()
    clear()


def test_a_planted_pint_pickle_under_home_is_never_loaded(tmp_path, monkeypatch, pint_cache_names, fresh_units):
    home = tmp_path / "home"
    _plant(pint_cache_names, home / ".cache" / "pint", tmp_path / "ran")
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.setenv("SYNTH_CACHE_DIR", str(tmp_path / "cache"))  # missing, in a parent of ours: made
    assert fresh_units.to_si("2.52 N*m/deg", "torsional_stiffness") == pytest.approx(2.52 * 180 / 3.141592653589793)
    assert fresh_units.registry().cache_folder is None
    assert not (tmp_path / "ran").exists()
    assert (tmp_path / "cache" / "units.json").is_file()
    # the control: the planted pickle does run code when pint's disk cache is used
    import pint

    try:
        pint.UnitRegistry(cache_folder=home / ".cache" / "pint")
    except Exception:  # the payload returns None where pint expects its definitions
        pass
    assert (tmp_path / "ran").exists()


# -- the one cache root rule ----------------------------------------------------------------------------


def _tiny_function():
    import casadi as ca

    x = ca.SX.sym("x", 2)
    return ca.Function("tiny_cache_probe", [x], [ca.sin(x) * 3.0 + x[0] * x[1]])


def test_a_cache_root_in_a_missing_folder_is_not_made_and_the_run_goes_on(tmp_path, monkeypatch, capsys, fresh_units):
    from synth import cache, jit
    from synth.optimise import compiled

    monkeypatch.setattr(cache, "_NOTED", [])
    monkeypatch.setenv("SYNTH_CACHE_DIR", str(tmp_path / "nonexistent" / "x"))
    assert main(["evaluate", str(EXAMPLE), "--out", str(tmp_path / "r"), "--json"]) == 0
    assert fresh_units.to_si("3 inch", "length") == pytest.approx(0.0762)  # remembered nowhere
    assert not (tmp_path / "nonexistent").exists()
    assert cache.cache_root() is None and fresh_units._memo_path() is None
    with pytest.raises(OSError):
        jit.cache_dir()
    with pytest.raises(OSError):
        compiled._record_path("0" * 32)
    assert jit.compile_library("tiny_cache_probe", [_tiny_function()]) is None  # no cache: the VM
    assert jit.compiled(_tiny_function()) is None
    assert not (tmp_path / "nonexistent").exists()
    captured = capsys.readouterr()
    json.loads(captured.out)
    notes = [line for line in captured.err.splitlines() if "cache" in line]
    assert len(notes) == 1 and "running without a cache" in notes[0] and "Traceback" not in captured.err


def test_the_cache_root_rule(tmp_path, monkeypatch, capsys):
    from synth import cache, jit

    monkeypatch.setattr(cache, "_NOTED", [])
    mine = tmp_path / "mine"
    mine.mkdir(mode=0o700)
    # a missing root inside a folder of this user's is made, 0700, and nothing above it
    monkeypatch.setenv("SYNTH_CACHE_DIR", str(mine / "c"))
    assert cache.cache_root() == mine / "c" and (os.stat(mine / "c").st_mode & 0o777) == 0o700
    assert jit.cache_dir() == mine / "c" / "jit"
    assert capsys.readouterr().err == ""
    # the default: $XDG_CACHE_HOME/synth, made only when $XDG_CACHE_HOME exists
    monkeypatch.delenv("SYNTH_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "nothere"))
    assert cache.cache_root() is None and not (tmp_path / "nothere").exists()
    monkeypatch.setenv("XDG_CACHE_HOME", str(mine))
    assert cache.cache_root() == mine / "synth"
    # a root (or its parent) that others can write, a file, a link to a folder others can write: not used
    shared = tmp_path / "shared"
    shared.mkdir()
    os.chmod(shared, 0o777)
    (tmp_path / "file").write_text("x")
    (tmp_path / "link").symlink_to(shared)
    for root in (shared, shared / "c", tmp_path / "file", tmp_path / "link"):
        monkeypatch.setenv("SYNTH_CACHE_DIR", str(root))
        assert cache.cache_root() is None, root
    assert not (shared / "c").exists()
    with pytest.raises(OSError):
        jit.cache_dir()
    # a jit folder inside the root that others can write (or a link) is not used either
    monkeypatch.setenv("SYNTH_CACHE_DIR", str(mine / "c"))
    os.chmod(mine / "c" / "jit", 0o777)
    with pytest.raises(OSError):
        jit.cache_dir()
    assert not jit.trusted(mine / "c" / "jit" / "x.so")
    err = capsys.readouterr().err
    assert err.count("running without a cache") == 1  # one note a process, however often it is asked


# -- the sweep journal: keyed seals ----------------------------------------------------------------------

SWEEP = ["sweep", str(PROBLEMS / "liu2018.toml"), "--front", "3", "--json", "--quiet", "--no-plots"]


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A finished sweep with a front of 3 (2 anchors, 3 points): its output folder and JSON object."""
    out = tmp_path_factory.mktemp("swept") / "o"
    assert main([*SWEEP, "--out", str(out)]) == 0
    return out


@pytest.fixture
def sweep_copy(swept, tmp_path, capsys):
    """(args, output folder, journal path, key path, the first run's table) of a copy of the sweep."""
    capsys.readouterr()
    out = tmp_path / "o"
    shutil.copytree(swept, out, symlinks=True)
    (journal,) = (out / "sweep-journal").glob("*.jsonl")
    key = journal.with_suffix(".key")
    return [*SWEEP, "--out", str(out)], out, journal, key, pd.read_parquet(out / "sweep" / "sweep.parquet")


def _old_unkeyed_seal(record) -> str:
    """The seal of the second round: a public hash anyone can recompute."""
    body = json.dumps(record, allow_nan=True, sort_keys=True).encode()
    return hashlib.sha256(b"synth-journal\0" + body).hexdigest()[:32]


def _rewrite(journal, edit):
    """Apply ``edit(record) -> (record, seal function)`` to every line; returns the records edited."""
    lines, edited = [], []
    for line in journal.read_text().splitlines():
        outer = json.loads(line)
        new = edit(outer["record"])
        if new is not None:
            record, seal = new
            outer = {"record": record, "sum": seal(record)}
            edited.append(record["id"])
        lines.append(json.dumps(outer, allow_nan=True, sort_keys=True))
    journal.write_text("\n".join(lines) + "\n")
    return edited


def _run(capsys, args):
    code = main(args)
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return json.loads(captured.out)


def test_a_journal_line_resealed_with_the_public_hash_is_computed_again(sweep_copy, capsys):
    args, out, journal, _, first = sweep_copy
    best = first.loc[first["max_force_error"].idxmin(), "point"]

    def edit(record):
        if record["id"] != best:
            return None
        record["row"]["max_force_error"] = 0.001
        return record, _old_unkeyed_seal

    assert _rewrite(journal, edit) == [best]
    again = _run(capsys, args)
    assert again["computed"] == 1 and again["resumed"] == 4
    table = pd.read_parquet(out / "sweep" / "sweep.parquet")
    row = table.set_index("point").loc[best]
    assert row["max_force_error"] == pytest.approx(first.set_index("point").loc[best, "max_force_error"], rel=1e-6)
    assert row["max_force_error"] > 1.0


def _keyed(key):
    from synth.explore.store import _body, _seal, read_key

    secret = read_key(key)
    assert secret is not None
    return lambda record: _seal(secret, _body(record))


@pytest.mark.parametrize(
    "forge", ["public_hash", "wrong_length", "negative_energy", "nan_error", "text_design", "point_as_anchor"]
)
def test_a_forged_anchor_is_computed_again_not_an_internal_error(sweep_copy, capsys, forge):
    args, out, journal, key, first = sweep_copy
    seal = _old_unkeyed_seal if forge == "public_hash" else _keyed(key)

    def edit(record):
        if record["id"] != "g0.lo":
            return None
        a = record["anchor"]
        if forge == "negative_energy":
            a["spring_energy_max"] = -5.0
        elif forge in ("public_hash", "wrong_length"):
            a["design"] = a["design"][:3]
        elif forge == "nan_error":
            a["max_force_error"] = float("nan")
        elif forge == "text_design":
            a["design"][0] = "1e3"
        else:  # an anchor's id holding a point's record
            record = {"id": "g0.lo", "row": {"status": "optimal"}, "warm": None}
        return record, seal

    assert _rewrite(journal, edit) == ["g0.lo"]
    again = _run(capsys, args)  # no exit 4 ("internal error: ValueError")
    assert again["computed"] == 1
    table = pd.read_parquet(out / "sweep" / "sweep.parquet")
    pd.testing.assert_series_equal(table["spring_energy_max"], first["spring_energy_max"], rtol=1e-6)


@pytest.mark.parametrize("damage", ["mode_0644", "mode_0660", "other_owner", "link", "missing", "garbage"])
def test_a_journal_key_that_is_not_the_users_alone_is_not_trusted(sweep_copy, capsys, monkeypatch, damage):
    from synth.explore.store import Journal, read_key

    args, out, journal, key, first = sweep_copy
    assert (os.stat(key).st_mode & 0o777) == 0o600
    old = key.read_bytes()
    holder = Journal(journal.parent, journal.stem)
    assert len(holder.load()) == 5  # the untouched copy is trusted
    if damage == "mode_0644":
        os.chmod(key, 0o644)
    elif damage == "mode_0660":
        os.chmod(key, 0o660)
    elif damage == "other_owner":
        real = os.getuid()
        monkeypatch.setattr(os, "getuid", lambda: real + 1)  # the key's owner is now someone else
    elif damage == "link":
        os.replace(key, key.with_name("elsewhere"))
        key.symlink_to(key.with_name("elsewhere"))
    elif damage == "missing":
        key.unlink()
    else:
        key.write_text("not a key\n")
    assert read_key(key) is None
    assert Journal(journal.parent, journal.stem).load() == {}
    monkeypatch.undo()
    if damage == "other_owner":  # a real other owner needs root (the simulated one above stands in)
        if os.getuid() != 0:
            return
        os.chown(key, 65534, 65534)
    elif damage not in ("mode_0644", "link"):
        return  # the whole run below costs a second and a half: shown for the cases the issue names
    again = _run(capsys, args)
    assert again["computed"] == 5 and again["resumed"] == 0  # every line computed again ...
    assert not key.is_symlink() and (os.stat(key).st_mode & 0o777) == 0o600 and os.stat(key).st_uid == os.getuid()
    assert key.read_bytes() != old  # ... under a new key
    table = pd.read_parquet(out / "sweep" / "sweep.parquet")
    pd.testing.assert_series_equal(table["max_force_error"], first["max_force_error"], rtol=1e-6)
    assert _run(capsys, args)["computed"] == 0  # and the new key is trusted from then on


def test_journal_records_of_the_wrong_shape_are_refused_even_when_sealed(tmp_path, swept):
    from synth.explore.store import Journal, _sealed, _verified, read_key

    (journal,) = (swept / "sweep-journal").glob("*.jsonl")
    secret = read_key(journal.with_suffix(".key"))
    records = list(Journal(journal.parent, journal.stem).load().values())
    point = next((r for r in records if r.get("warm")), None) or next(r for r in records if "row" in r)
    anchor = next(r for r in records if "anchor" in r)
    for r in (point, anchor):
        assert _verified(_sealed(r, secret), secret) == r
        assert _verified(_sealed(r, b"\0" * 32), secret) is None  # another key

    def changed(record, path, value):
        record = json.loads(json.dumps(record))
        target = record
        for k in path[:-1]:
            target = target[k]
        if value is KeyError:
            del target[path[-1]]
        else:
            target[path[-1]] = value
        return record

    bad = [
        changed(point, ["row", "max_force_error"], -1.0),
        changed(point, ["row", "max_force_error"], "0.001"),
        changed(point, ["row", "status"], "great"),
        changed(point, ["row", "passed"], 1),
        changed(point, ["row", "k"], float("inf")),
        changed(point, ["row", "iterations"], -3),
        changed(point, ["row", "L_tor"], KeyError),
        changed(point, ["row", "margin.r_min"], "x"),
        changed(point, ["row", "surprise"], 1.0),
        changed(point, ["id"], "g0.lo"),
        changed(point, ["id"], 5),
        changed(point, ["warm"], {"x": [1.0]}),
        changed(point, ["row"], []),
        changed(anchor, ["anchor", "design"], [1.0] * 11),
        changed(anchor, ["anchor", "status"], 3),
        changed(anchor, ["anchor", "spring_energy_max"], 1e300),
        changed(anchor, ["id"], "g0.f1"),
        changed(anchor, ["anchor"], None),
        {"id": "g0.lo"},
        [],
        "x",
        None,
    ]
    if point["warm"] is not None:
        bad.append(changed(point, ["warm", "lam_x"], point["warm"]["lam_x"][:-1]))
        bad.append(changed(point, ["warm", "x", 0], float("nan")))
    for record in bad:
        assert _verified(_sealed(record, secret), secret) is None, record
    assert _verified(b'{"record": {"id": "g0.lo"}, "sum": 5}', secret) is None
    assert _verified(b"[" * 100000, secret) is None


def test_the_default_root_makes_the_xdg_cache_folder_in_the_users_home(tmp_path, monkeypatch, capsys):
    """A fresh account without ~/.cache still gets a cache (the XDG default made, 0700), nothing above it."""
    from synth import cache

    monkeypatch.setattr(cache, "_NOTED", [])
    home = tmp_path / "home"
    home.mkdir(mode=0o700)
    monkeypatch.delenv("SYNTH_CACHE_DIR", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(home))
    assert cache.cache_root() == home / ".cache" / "synth"
    assert (os.stat(home / ".cache").st_mode & 0o777) == 0o700
    assert capsys.readouterr().err == ""
    monkeypatch.setenv("HOME", str(tmp_path / "nohome"))  # a home folder that is missing is never made
    assert cache.cache_root() is None and not (tmp_path / "nohome").exists()


def test_a_warm_start_of_another_programs_shape_is_solved_cold():
    """A journalled neighbour (sealed with the user's own key) whose vectors do not fit the program is no
    warm start: the point is solved cold, never an internal error."""
    import numpy as np

    from synth.api import load
    from synth.explore.point import fits, solve_point
    from synth.optimise.nlp import LSMProgram

    problem = load(PROBLEMS / "liu2018.toml")
    program = LSMProgram(problem)
    good_row, warm = solve_point(problem, program)
    assert good_row["status"] == "optimal" and warm is not None and fits(program, warm)
    for bad in (
        {**warm, "x": warm["x"][:3]},
        {**warm, "lam_g": warm["lam_g"] + [0.0]},
        {**warm, "x": [float("nan")] * len(warm["x"])},
        {k: v for k, v in warm.items() if k != "lam_x"},
    ):
        assert not fits(program, bad)
        row, _ = solve_point(problem, program, warm=bad)
        assert row["status"] == "optimal" and not row["warm_started"]
        assert np.isclose(row["max_force_error"], good_row["max_force_error"], rtol=1e-6)


@pytest.mark.parametrize("memo", ["deep", "other_pint", "hand_edited"])
def test_a_tampered_unit_memo_is_ignored_not_trusted_or_fatal(tmp_path, memo):
    """A memo nested 100,000 deep (no RecursionError), written for another pint (with a 1 % wrong mm), or
    sealed by this cache and then edited by hand (mm doubled, the seal kept: the hostile review's attack), is
    ignored: the run reads its units afresh and gets them right."""
    from importlib.metadata import version

    from synth.cache import write_private_json

    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    path = cache / "units.json"
    if memo == "deep":
        path.write_text("[" * 100_000 + "]" * 100_000)
    elif memo == "other_pint":
        path.write_text(json.dumps({"pint": "0.1", "unit:mm": [0.00101, "[length]", False]}))
    else:
        write_private_json(path, {"pint": version("pint"), "unit:mm": [0.001, "[length]", False]})
        text = path.read_text()
        assert '"sum"' in text and "0.001," in text
        path.write_text(text.replace("0.001,", "0.002,"))
    os.chmod(path, 0o600)
    env = {**os.environ, "SYNTH_CACHE_DIR": str(cache), "SYNTH_JIT": "0"}
    proc = subprocess.run(
        [sys.executable, "-m", "synth", "evaluate", str(EXAMPLE), "--json", "--no-plots", "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    e = json.loads(proc.stdout)["design"]["e"]
    assert e == pytest.approx(0.1, rel=1e-12)  # 100 mm, not 101 mm


def test_a_relative_cache_dir_is_not_used(tmp_path, monkeypatch, capsys):
    """SYNTH_CACHE_DIR=rel would make the cache in the working directory, which synth never writes."""
    from synth import cache

    monkeypatch.setattr(cache, "_NOTED", [])
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SYNTH_CACHE_DIR", "rel/cache")
    assert cache.cache_root() is None and not (tmp_path / "rel").exists()
    assert "must be an absolute path" in capsys.readouterr().err


def test_a_memo_is_trusted_only_with_this_caches_seal(tmp_path):
    """synth.cache's memos (units, loop windows) carry an HMAC under the cache's own secret (seal.key, 0600): the
    memo as written reads back; edited data, a foreign seal, an unsealed object or another cache's secret do not."""
    from synth.cache import read_private_json, write_private_json

    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    path = cache / "loop.json"
    write_private_json(path, {"k": {"low": 1.0, "high": 2.0}})
    assert read_private_json(path, 1 << 20) == {"k": {"low": 1.0, "high": 2.0}}
    key = cache / "seal.key"
    assert key.stat().st_mode & 0o777 == 0o600 and len(key.read_text()) == 64
    outer = json.loads(path.read_text())
    for bad in (
        {**outer, "data": {"k": {"low": 1.0, "high": 1e6}}},  # a planted window, the old seal
        {**outer, "sum": "0" * 64},
        outer["data"],  # unsealed, as an older synth wrote it
    ):
        path.write_text(json.dumps(bad))
        os.chmod(path, 0o600)
        assert read_private_json(path, 1 << 20) == {}
    path.write_text(json.dumps(outer))
    os.chmod(path, 0o600)
    key.write_text("1" * 64)  # another secret: nothing sealed before is trusted
    assert read_private_json(path, 1 << 20) == {}
