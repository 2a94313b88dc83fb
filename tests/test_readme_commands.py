"""README.md's command table lists exactly the commands of synth.cli, and each row's flags exist in that
command's parser (the parser is the one source; the table is checked against it)."""

from __future__ import annotations

import argparse
import re

from synth import cli
from tests.conftest import ROOT

ROW = re.compile(r"^\| `synth ([a-z][a-z-]*)([^`]*)` \|", re.M)


def _table() -> dict:
    """command -> the flags its README row names."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    rows: dict = {}
    for m in ROW.finditer(text):
        assert m.group(1) not in rows, f"README lists synth {m.group(1)} twice"
        rows[m.group(1)] = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", m.group(2)))
    return rows


def _parsers() -> dict:
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def test_the_table_lists_exactly_the_commands():
    rows, parsers = _table(), _parsers()
    assert set(rows) == set(parsers) == set(cli.COMMANDS), (
        f"README has {sorted(set(rows) - set(parsers))} that synth has not, misses {sorted(set(parsers) - set(rows))}"
    )


def test_every_flag_of_a_row_exists_in_its_command():
    parsers = _parsers()
    for command, flags in _table().items():
        known = {s for a in parsers[command]._actions for s in a.option_strings}
        assert flags <= known, f"synth {command}: README names {sorted(flags - known)}, not options of the command"


def test_the_check_sees_a_wrong_row():
    """The table's pattern reads the rows as written, and a flag the parser lacks is told apart."""
    sample = "| `synth tune FILE [--seed N] [--no-such-flag]` | what | writes | exit |\n"
    m = ROW.search(sample)
    assert m and m.group(1) == "tune"
    flags = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", m.group(2)))
    known = {s for a in _parsers()["tune"]._actions for s in a.option_strings}
    assert flags - known == {"--no-such-flag"}


#: The options every command has (README describes them once, below the table).
COMMON = {"--help", "--json", "--out", "--force", "--quiet", "--plots", "--no-plots"}


def test_every_option_of_a_command_is_in_its_row():
    parsers, text = _parsers(), (ROOT / "README.md").read_text(encoding="utf-8")
    for command, flags in _table().items():
        own = {s for a in parsers[command]._actions for s in a.option_strings if s.startswith("--")} - COMMON
        assert own <= flags, f"synth {command}: README's row lacks {sorted(own - flags)}"
    for flag in COMMON - {"--help", "--no-plots"}:
        assert f"`{flag}" in text, f"README does not describe {flag}"
