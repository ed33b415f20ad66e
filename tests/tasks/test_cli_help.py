"""The command line speaks plainly: --version, a one-sentence top-level help, help for every option, no
reStructuredText markup, progress bars only on a terminal."""

import argparse
import io
import re

import pytest

from tasks.cli import build_parser, main


def _parsers(parser: argparse.ArgumentParser, path=("ttm",)):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, (*path, name))


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and re.fullmatch(r"ttm \d+\.\d+\.\d+\S*\n", capsys.readouterr().out)


def test_the_top_level_help_says_in_one_sentence_what_ttm_does():
    description = build_parser().description
    assert description.count(". ") == 0 and description.endswith(".") and "demonstrations" in description and "robot" in description


def test_every_option_of_every_command_has_help_without_markup():
    parsers = list(_parsers(build_parser()))
    assert len(parsers) >= 8
    for path, parser in parsers:
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            assert action.help and action.help != argparse.SUPPRESS and len(action.help) > 8, f"{' '.join(path)} {action.dest}: no help"
        text = parser.format_help()
        assert "``" not in text and not re.search(r":[a-z]+:`", text), f"{' '.join(path)}: markup in the help"


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize("terminal", [False, True])
def test_the_progress_bar_is_drawn_only_on_a_terminal(monkeypatch, capsys, terminal):
    stream = _Terminal() if terminal else io.StringIO()
    monkeypatch.setattr("sys.stderr", stream)
    assert main(["eval", "motor_disassembly", "--scenarios", "2", "--seed", "1"]) == 0
    err = stream.getvalue()
    if terminal:
        assert "2/2" in err and "motor_disassembly" in err
    else:
        assert "\r" not in err and "2/2" not in err
    assert "motor_disassembly: 216 demonstrations" in capsys.readouterr().out
