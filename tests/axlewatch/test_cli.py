"""The command line: every subcommand has a useful --help; bad settings stop it clearly."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from axlewatch.cli import COMMANDS, build_parser, main


def command_names() -> list[str]:
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return sorted(action.choices)  # type: ignore[arg-type]


def test_every_documented_subcommand_is_registered() -> None:
    names = set(command_names())
    assert {"serve", "dashboard", "simulate", "worker", "analyze", "demo"} <= names
    assert len(names) == len(COMMANDS)


@pytest.mark.parametrize("name", command_names())
def test_subcommand_help_describes_it(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main([name, "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: axlewatch {name}")
    assert len(out.splitlines()) >= 3


def test_console_script_runs_in_a_subprocess() -> None:
    script = Path(sys.executable).with_name("axlewatch")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "axlewatch"]
    result = subprocess.run([*command, "--help"], capture_output=True, text=True)
    assert result.returncode == 0
    assert "serve" in result.stdout and "analyze" in result.stdout


def test_no_command_prints_help_and_fails(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_invalid_setting_stops_with_its_name(
    clean_env: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("AXLEWATCH_PORT", "0")
    assert main(["serve"]) == 2
    assert "AXLEWATCH_PORT" in capsys.readouterr().err
