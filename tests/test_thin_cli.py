"""A library that checks its own arguments, a command line that only translates (issue 16, item 2).

- the command line imports from synth only the API, the writers of the outputs, the output folders and
  the errors (at module level and inside functions), and every command runs behind the one prelude;
- each precondition is the library's own: ``synth.tune``, ``synth.identify``, ``synth.calibrate``,
  ``synth.sweep``, ``synth.export``, ... refuse a bad argument with one line naming the argument, never
  an option of the command line;
- the same bad input through the command line is still exit 2 and one line naming the option;
- no error message of the library names ``<command line>`` or an option (``--out``), bar those of
  modules still to be changed by their owners (listed in PENDING, which may only shrink).
"""

from __future__ import annotations

import ast
import json
import math
import re
import tomllib
from pathlib import Path

import pytest

import synth
import synth.api as api
from synth.cli import FLAGS, build_parser, main, on_command_line
from synth.errors import ProblemError
from tests.conftest import EXAMPLE, PROBLEMS, ROOT

CLI = ROOT / "synth" / "cli.py"
#: What synth/cli.py may import from synth: the API, what each command writes, the output folders and
#: JSON text (synth.io), the errors; and the package itself for ``__version__`` only.
ALLOWED = {"synth.api", "synth.outputs", "synth.io", "synth.errors"}
#: An option of the command line in a message: ``--out``, ``--skip-simulation`` (not ``-->`` or ``1--2``).
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z-]*")
PAPER = PROBLEMS / "liu2018.toml"


def tables(drop=(), **changes) -> dict:
    data = tomllib.loads(EXAMPLE.read_text())
    for key in drop:
        data.pop(key, None)
    data.update(changes)
    return data


def write(tmp_path, data, name="p.json") -> Path:
    path = Path(tmp_path) / name
    path.write_text(json.dumps(data))
    return path


def no_grid() -> dict:
    return tables(scenarios=[s for s in tables()["scenarios"] if s["kind"] != "excitation_grid"])


def csv_data(tmp_path) -> Path:
    path = Path(tmp_path) / "d.csv"
    f = [0.1 * 1.3**i for i in range(20)]
    path.write_text("frequency,real,imag\n" + "".join(f"{x},{1 / (1 + x * x)},{-x / (1 + x * x)}\n" for x in f))
    return path


def clean(message: str) -> bool:
    return "<command line>" not in message and not FLAG.search(message)


def one_line(capsys, code) -> tuple[str, dict]:
    cap = capsys.readouterr()
    assert code == 2, cap.err + cap.out[-300:]
    err = cap.err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err, json.loads(cap.out)["error"] if cap.out.strip() else {}


@pytest.fixture(scope="module")
def example():
    return synth.load(EXAMPLE)


# -- (a) the command line only translates ---------------------------------------------------------


def _synth_imports(tree) -> list[tuple[str, tuple, int]]:
    """(module, names, line) of every import of synth in the tree, module level and inside functions."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, (), node.lineno) for a in node.names if a.name.split(".")[0] == "synth"]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module.split(".")[0] == "synth":
            found.append((node.module, tuple(a.name for a in node.names), node.lineno))
        elif isinstance(node, ast.ImportFrom) and node.level > 0:
            found.append(("." * node.level + (node.module or ""), (), node.lineno))
    return found


def test_the_command_line_imports_only_the_api_the_outputs_io_and_errors():
    tree = ast.parse(CLI.read_text())
    imports = _synth_imports(tree)
    assert any(m == "synth.api" for m, _, _ in imports)
    inside = [
        n
        for f in ast.walk(tree)
        if isinstance(f, ast.FunctionDef)
        for n in ast.walk(f)
        if isinstance(n, (ast.Import, ast.ImportFrom))
    ]
    assert inside, "the check must see the imports inside functions too"
    for module, names, line in imports:
        if module == "synth":  # the package itself: its version only (``from synth import __version__``)
            assert set(names) <= {"__version__"}, (line, names)
        else:
            assert module in ALLOWED, f"synth/cli.py:{line} imports {module}"
    # no dynamic imports around the rule either
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
    assert not [
        c
        for c in calls
        if getattr(c.func, "id", None) == "__import__" or getattr(c.func, "attr", None) == "import_module"
    ]


def test_the_check_catches_a_planted_import():
    planted = CLI.read_text() + "\n\ndef _planted():\n    from synth.optimise.suggest import suggestions\n"
    bad = [m for m, _, _ in _synth_imports(ast.parse(planted)) if m not in ALLOWED | {"synth"}]
    assert bad == ["synth.optimise.suggest"]


def test_every_command_runs_behind_the_one_prelude():
    tree = ast.parse(CLI.read_text())
    commands = [f for f in tree.body if isinstance(f, ast.FunctionDef) and f.name.startswith("cmd_")]
    assert len(commands) == 10
    for f in commands:
        decorators = [d.func.id for d in f.decorator_list if isinstance(d, ast.Call)]
        assert decorators == ["runner"], f.name
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, parser in sub.choices.items():
        func = parser.get_default("func")
        assert func.__name__.startswith("cmd_") and hasattr(func, "__wrapped__"), name
    # the results root is resolved in one place (with the name check): Run.resolve
    roots = [n for n in ast.walk(tree) if isinstance(n, ast.Constant) and n.value == "results"]
    resolve = next(n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name == "resolve")
    assert roots and all(any(r is m for m in ast.walk(resolve)) for r in roots)


def test_the_sweep_root_is_name_checked_like_every_other(tmp_path, capsys, monkeypatch):
    """cmd_sweep uses the prelude's root: a name that is not a folder name stops it before anything is made
    (a [problem] name is checked at load too, so the check is shown on the prelude itself)."""
    from synth.cli import Run

    args = build_parser().parse_args(["sweep", str(PAPER)])
    run = Run(args, "sweep")
    with pytest.raises(ProblemError) as err:
        run.resolve("../escape", str(PAPER), "problem.name", "a results name")
    assert err.value.key == "problem.name"
    assert run.resolve("liu2018", str(PAPER), "problem.name", "a results name") == Path("results") / "liu2018"
    assert run.target("sweep-journal") == Path("results") / "liu2018" / "sweep-journal"


def test_an_argument_error_is_shown_as_its_option():
    shown = on_command_line(ProblemError("<python>", "vary count=7; vary e_max=0.1 m", "a point", "x"))
    assert (shown.file, shown.key) == ("<command line>", "--vary count=7; --vary e_max=0.1 m")
    shown = on_command_line(ProblemError("<python>", "zeros/poles", "0 <= zeros <= poles", "2 zeros, 1 poles"))
    assert str(shown) == "<command line>: --zeros/--poles: expected 0 <= zeros <= poles, found 2 zeros, 1 poles"
    shown = on_command_line(ProblemError("p.toml", "[dynamics]", "a section (or skip_simulation=True)", "nothing"))
    assert str(shown) == "p.toml: [dynamics]: expected a section (or --skip-simulation), found nothing"
    same = ProblemError("p.toml", "dynamics.J2", "a mass moment of inertia", "'200 mm'")
    assert on_command_line(same) is same
    assert set(FLAGS.values()) <= {
        a
        for p in build_parser()._subparsers._group_actions[0].choices.values()
        for act in p._actions
        for a in act.option_strings
    }


# -- (b) the library refuses a bad argument itself, naming the argument ------------------------------


def _refused(call) -> ProblemError:
    with pytest.raises(ProblemError) as err:
        call()
    message = str(err.value)
    assert "\n" not in message and clean(message), message
    return err.value


@pytest.mark.parametrize(
    "kwargs,key",
    [
        ({"seed": -1}, "seed"),
        ({"seed": 2**32}, "seed"),
        ({"seed": True}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"objective": "fastest"}, "objective"),
        ({"objective": ["grid"]}, "objective"),
    ],
)
def test_tune_refuses_bad_arguments_itself(example, kwargs, key):
    err = _refused(lambda: synth.tune(example, **kwargs))
    assert (err.file, err.key) == ("<python>", key)


def test_tune_refuses_a_grid_without_its_sections(example):
    err = _refused(lambda: synth.tune(synth.load(no_grid()), objective="grid"))
    assert err.key == "[[scenarios]]" and 'objective="grid"' in str(err)
    err = _refused(lambda: synth.tune(synth.load(tables(drop=("dynamics",))), objective="grid"))
    assert err.key == "[dynamics]"
    err = _refused(lambda: synth.tune(synth.load(tables(drop=("dynamics", "plant")))))
    assert err.key == "[plant]" and "neither" in str(err)


@pytest.mark.parametrize("zeros,poles", [(2, 1), (-1, 1), (0, 0), (0, 13), (True, 1), (0, 1.0), ("1", 2)])
def test_identify_refuses_bad_orders_before_reading_anything(zeros, poles):
    err = _refused(lambda: synth.identify("no such file.csv", zeros, poles))
    assert (err.file, err.key) == ("<python>", "zeros/poles")
    assert str(err).startswith("<python>: zeros/poles: expected 0 <= zeros <= poles and 1 <= poles <= 12")


def test_identify_names_the_data_file_and_refuses_data_of_another_kind(tmp_path):
    bad = tmp_path / "few.csv"
    bad.write_text("frequency,real,imag\n1,1,0\n2,1,0\n")
    err = _refused(lambda: synth.identify(bad, 1, 2))
    assert err.file == str(bad)
    assert _refused(lambda: synth.identify(5, 0, 1)).key == "data"
    ident = synth.identify(csv_data(tmp_path), 0, 1)
    assert len(ident.poles) == 1


@pytest.mark.parametrize(
    "band", [(10, 1), (1, 1.5), (0.001, 1), (1, 2000), (math.nan, 5), (1, math.inf), "10", (1, 2, 3), 5, ("a", "b")]
)
def test_calibrate_refuses_a_bad_band_by_one_rule(example, band):
    err = _refused(lambda: synth.calibrate(example, band_hz=band))
    assert (err.file, err.key) == ("<python>", "band_hz")


def test_the_one_band_rule():
    from synth.frequency.calibrate import check_band

    ok = [(0.01, 0.02), (0.1, 15), (1, 1000), (500, 1000)]
    bad = [(0.005, 1), (1, 1.99), (0.0, 1), (-1, 1), (1, 1001), (2, 1)]
    assert [check_band(b) for b in ok] == [tuple(map(float, b)) for b in ok]
    for b in bad:
        with pytest.raises(ProblemError, match="band_hz"):
            check_band(b)


def test_calibrate_refuses_what_it_cannot_fit_before_any_work():
    err = _refused(lambda: synth.calibrate(synth.load(tables(drop=("plant",)))))
    assert err.key == "[plant]" and "data=..." in str(err)
    err = _refused(lambda: synth.calibrate(synth.load(tables(drop=("dynamics",)))))
    assert err.key == "[dynamics]"


@pytest.mark.parametrize(
    "kwargs,key",
    [
        ({"vary": ["bogus=1:2:3"]}, "vary"),
        ({"vary": ["count=6:10:4"]}, "vary"),
        ({"vary": "count"}, "vary"),
        ({"vary": 5}, "vary"),
        ({"front": 0}, "front"),
        ({"front": -1}, "front"),
        ({"front": 3, "workers": 0}, "workers"),
        ({"front": 3, "chain": 0}, "chain"),
        ({"front": 3, "scheduler": 5}, "scheduler"),
    ],
)
def test_sweep_refuses_bad_arguments_before_solving(kwargs, key, monkeypatch):
    import synth.explore

    monkeypatch.setattr(synth.explore, "run", lambda *a, **k: pytest.fail("solved"))
    err = _refused(lambda: synth.sweep(PAPER, **kwargs))
    assert err.file == "<python>" and err.key.split(" ")[0] == key, str(err)


def test_a_sweep_point_names_the_vary_argument():
    data = tomllib.loads((PROBLEMS / "liu2018_phi.toml").read_text())
    data["springs"]["count"] = 8
    data["variables"]["phi"] = {"min": "-20 deg", "max": "20 deg"}  # phi free: an odd count is refused
    err = _refused(lambda: api.plan_sweep(synth.load(data), vary=["count=8,7"]))
    assert (err.file, err.key) == ("<python>", "vary count=7") and "variables.phi" in str(err)


@pytest.mark.parametrize(
    "kwargs,key",
    [
        ({"formats": ["docx"]}, "formats"),
        ({"formats": "md,docx"}, "formats"),
        ({"formats": []}, "formats"),
        ({"material": "nope"}, "material"),
        ({"material": 5}, "material"),
        ({"verify": "yes"}, "verify"),
    ],
)
def test_export_refuses_bad_arguments_itself(example, kwargs, key):
    err = _refused(lambda: synth.export(example, **kwargs))
    assert (err.file, err.key) == ("<python>", key)


def test_export_names_its_out_argument(example, tmp_path):
    user = tmp_path / "user"
    user.mkdir()
    (user / "notes.txt").write_text("mine")
    err = _refused(lambda: synth.export(example, out=user, formats=["json"]))
    assert (err.file, err.key) == ("<python>", "out") and "force=True" in str(err)


def test_simulate_verify_and_evaluate_refuse_what_they_cannot_do(example):
    err = _refused(lambda: synth.simulate(example, scenarios=["nope"]))
    assert (err.file, err.key) == ("<python>", "scenarios") and "fixed_end" in str(err)
    assert _refused(lambda: synth.simulate(example, scenarios="fixed_end")).key == "scenarios"
    no_dynamics = synth.load(tables(drop=("dynamics",)))
    assert _refused(lambda: synth.simulate(no_dynamics)).key == "[dynamics]"
    err = _refused(lambda: synth.verify(no_dynamics))
    assert err.key == "[dynamics]" and "skip_simulation=True" in str(err)
    assert _refused(lambda: synth.verify(example, skip_simulation="no")).key == "skip_simulation"
    assert _refused(lambda: synth.evaluate(synth.load(tables(drop=("design",))))).key == "[design]"


@pytest.mark.parametrize(
    "kwargs,key",
    [
        ({"cycles": 0}, "cycles/points/amplitude_deg"),
        ({"points": 1}, "cycles/points/amplitude_deg"),
        ({"amplitude_deg": 11}, "cycles/points/amplitude_deg"),
        ({"amplitude_deg": math.nan}, "amplitude_deg"),
        ({"fmin_hz": -1}, "fmin_hz"),
        ({"fmax_hz": math.inf}, "fmax_hz"),
        ({"fmin_hz": 2, "fmax_hz": 1}, "fmin_hz/fmax_hz"),
        ({"fmin_hz": 0.001, "points": 1000, "cycles": 1000}, "fmin_hz/cycles/points"),
        ({"coulomb": "yes"}, "coulomb"),
    ],
)
def test_swept_sine_refuses_bad_arguments_itself(example, kwargs, key):
    err = _refused(lambda: api.swept_sine(example, **kwargs))
    assert (err.file, err.key) == ("<python>", key)


# -- (c) the command line: the same bad input, exit 2, one line naming the option ---------------------


def _cases(tmp):
    user = tmp / "user"
    user.mkdir(exist_ok=True)
    (user / "notes.txt").write_text("mine")
    ex, paper = str(EXAMPLE), str(PAPER)
    return [
        (["tune", ex, "--seed", "-1"], "<command line>: --seed: expected a whole number from 0 to 2**32 - 1"),
        (["tune", str(write(tmp, no_grid(), "nogrid.json")), "--objective", "grid"], "(--objective grid)"),
        (["identify", str(csv_data(tmp)), "--zeros", "2", "--poles", "1"], "<command line>: --zeros/--poles:"),
        (["calibrate", ex, "--band", "10", "1"], "<command line>: --band: expected 0.01 Hz <= low"),
        (["calibrate", ex, "--band", "0.001", "1"], "<command line>: --band:"),
        (["calibrate", ex, "--band", "nan", "5"], "<command line>: --band:"),
        (["calibrate", str(write(tmp, tables(drop=("plant",)), "noplant.json"))], "(or --data CSV)"),
        (
            ["sweep", paper, "--front", "0"],
            "<command line>: --front: expected something to sweep: --vary NAME=START:STOP:COUNT or --front N >= 1",
        ),
        (["sweep", paper, "--front", "3", "--workers", "0"], "<command line>: --workers:"),
        (["sweep", paper, "--vary", "bogus=1:2:3"], "<command line>: --vary:"),
        (["export", ex, "--format", "md,docx"], "<command line>: --format:"),
        (["export", ex, "--material", "nope"], "<command line>: --material:"),
        (["export", ex, "--format", "json", "--out", str(user)], "(pass --force to write into it anyway)"),
        (["simulate", ex, "--scenario", "nope"], "<command line>: --scenario: expected one of"),
        (["swept-sine", ex, "--cycles", "0"], "<command line>: --cycles/--points/--amplitude:"),
        (["swept-sine", ex, "--fmin", "-1"], "<command line>: --fmin:"),
        (["verify", str(write(tmp, tables(drop=("dynamics",)), "nodynamics.json"))], "(or --skip-simulation)"),
    ]


CASES = range(17)


@pytest.mark.parametrize("i", CASES)
def test_the_command_line_names_the_option(tmp_path, capsys, monkeypatch, i):
    monkeypatch.chdir(tmp_path)
    args, words = _cases(tmp_path)[i]
    before = sorted(p.name for p in tmp_path.iterdir())
    err, obj = one_line(capsys, main([*args, "--json"]))
    assert words in err, err
    assert "<python>" not in err and "_hz" not in err and "amplitude_deg" not in err
    assert obj["exit_code"] == 2 and obj["message"] in err
    if obj["file"] == "<command line>" and obj["key"]:
        assert obj["key"].startswith("--")
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing made: no results/, no stage


def test_the_command_line_shows_the_librarys_message_with_the_option(tmp_path, capsys, example):
    lib = _refused(lambda: synth.tune(example, seed=-1))
    err, obj = one_line(capsys, main(["tune", str(EXAMPLE), "--seed", "-1", "--json", "--out", str(tmp_path / "o")]))
    assert obj["message"] == str(lib).replace("<python>: seed:", "<command line>: --seed:")
    assert (obj["file"], obj["key"]) == ("<command line>", "--seed")


def test_the_cases_cover_every_case(tmp_path):
    assert len(_cases(tmp_path)) == len(CASES)


# -- (d) no library message names the command line ------------------------------------------------

#: Messages of modules still to change: module -> what they still name. Empty: every module names the
#: argument (``band_hz``, ``scenarios``, ``out``), and the command line translates (FLAGS, MENTIONS). May only shrink.
PENDING: dict = {}
#: The files of this item: none may name the command line in an error.
OWN = {"synth/api.py", "synth/outputs.py", "synth/frequency/tune.py", "synth/verification.py"}


def _raised_messages():
    """(module, line, what it names) of each raise outside synth/cli.py whose text names the command line."""
    found = []
    for path in sorted((ROOT / "synth").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel == "synth/cli.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Raise) and node.exc is not None:
                text = " ".join(
                    n.value for n in ast.walk(node.exc) if isinstance(n, ast.Constant) and isinstance(n.value, str)
                )
                names = ({"<command line>"} if "<command line>" in text else set()) | set(FLAG.findall(text))
                if names:
                    found.append((rel, node.lineno, names))
    return found


def test_no_error_of_the_library_names_the_command_line():
    found = _raised_messages()
    own = [f for f in found if f[0] in OWN]
    assert not own, own
    for module, line, names in found:
        assert names <= PENDING.get(module, set()), f"{module}:{line} names {sorted(names)}"


def test_the_scan_sees_a_planted_message(tmp_path):
    text = 'def f():\n    raise ProblemError("<command line>", "--band", "x", "y")\n'
    node = ast.parse(text).body[0].body[0]
    strings = " ".join(n.value for n in ast.walk(node.exc) if isinstance(n, ast.Constant))
    assert "<command line>" in strings and FLAG.findall(strings) == ["--band"]
    assert not FLAG.findall("0 <= zeros <= poles; x-->y; 1--2")


def test_the_errors_of_modules_below_the_api_name_the_argument(example, tmp_path, refusing_dask):
    """What the API passes on from modules below (io's folder checks, the Dask runner) names the argument."""
    err = _refused(
        lambda: (
            synth.export(example, out=tmp_path / "f.txt" / "x", formats=["json"])
            if (tmp_path / "f.txt").write_text("a file")
            else None
        )
    )
    assert (err.file, err.key) == ("<python>", "out")
    err = _refused(lambda: synth.sweep(PAPER, front=3, scheduler="tcp://127.0.0.1:1"))
    assert (err.file, err.key) == ("<python>", "scheduler")


def test_a_mention_in_any_error_is_said_as_its_option():
    from synth.errors import InfeasibleError

    shown = on_command_line(InfeasibleError("p.toml: no spring passes; try catalogue=CSV, another material=..."))
    assert isinstance(shown, InfeasibleError)
    assert str(shown) == "p.toml: no spring passes; try --catalogue CSV, another --material NAME"
    shown = on_command_line(ProblemError("low.csv", "errors", "fewer cells", "199 cells"))
    assert str(shown) == "low.csv: --errors: expected fewer cells, found 199 cells"
