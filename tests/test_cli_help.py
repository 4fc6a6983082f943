"""``--help`` wrapped to the terminal: every line fits, paragraphs and example commands kept readable."""

from __future__ import annotations

import pytest

from roughnav.cli.app import main

COMMANDS = [[], ["demo"], ["plan"], ["check"], ["figures"], ["simulate"], ["batch"], ["view"]]


@pytest.mark.parametrize("columns", [80, 60])
@pytest.mark.parametrize("command", COMMANDS, ids=[" ".join(c) or "roughnav" for c in COMMANDS])
def test_every_help_line_fits_the_terminal(
    command: list[str], columns: int, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("COLUMNS", str(columns))
    assert main([*command, "--help"]) == 0
    out = capsys.readouterr().out
    long = [line for line in out.splitlines() if len(line) > columns]
    assert not long, "\n".join(long)
    assert "example" in out


def test_long_example_commands_continue_with_a_backslash(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    assert main(["plan", "--help"]) == 0
    lines = capsys.readouterr().out.splitlines()
    first = next(i for i, line in enumerate(lines) if "--layers --nav2" in line or line.endswith(" \\"))
    command = []
    i = first
    while lines[i].endswith(" \\"):  # the pieces of one command, joined as a shell joins them
        command.append(lines[i][:-2].strip())
        i += 1
    command.append(lines[i].strip())
    assert " ".join(command).startswith("roughnav plan examples/two-landmarks/problem.toml --out")
    assert lines[i + 1].startswith("      ") and not lines[i + 1].startswith("        ")  # the explanation at 6


def test_wide_terminal_keeps_paragraphs_on_long_lines(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    assert main(["batch", "--help"]) == 0
    out = capsys.readouterr().out
    assert max(len(line) for line in out.splitlines()) > 100  # wrapped to the terminal, not to a fixed 80
    assert "  roughnav batch PROBLEM.toml QUERIES.csv --out DIR --scheduler tcp://127.0.0.1:8786\n" in out
