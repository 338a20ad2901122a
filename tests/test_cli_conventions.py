"""The CLI's one convention: every option has a help (with its default, from argparse's
formatter), and ``--seeds`` is a count everywhere; every command's ``--help`` runs."""

from __future__ import annotations

import argparse

import pytest

from seg_env.cli import build_parser, main
from seg_env.cliargs import parse_seed_list, positive


def commands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(sub.choices)


def test_the_commands_are_all_there():
    assert {"scenarios", "simulate", "reproduce", "crosscheck", "train", "evaluate",
            "benchmark", "sweep"} <= set(commands())  # fmt: skip


@pytest.mark.parametrize("name", sorted(commands()))
def test_every_option_has_a_help_and_seeds_is_a_count(name, capsys):
    parser = commands()[name]
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        label = "/".join(action.option_strings) or action.dest
        assert action.help and action.help != argparse.SUPPRESS, f"{name} {label}: no help"
        if "--seeds" in action.option_strings:
            assert action.type in (int, positive) and action.nargs is None, (
                f"{name} --seeds must be a count, got type {action.type}, nargs {action.nargs}"
            )
            assert action.metavar == "N" and "first N" in action.help
    with pytest.raises(SystemExit) as stop:
        main([name, "--help"])
    assert stop.value.code == 0
    text = capsys.readouterr().out
    if len(parser._actions) > 1:
        assert "(default:" in text, f"{name} --help shows no defaults"


def test_the_policy_helps_list_what_they_accept():
    helps = {a.dest: a.help for a in commands()["benchmark"]._actions}
    for word in ("inverse", "ppo-mixing-s0", "mpc:STREAM:K:H", "clairvoyant", "model.zip"):
        assert word in helps["policies"], word
    helps = {a.dest: a.help for a in commands()["evaluate"]._actions}
    assert "ppo-separation-s0" in helps["policy"] and "alias" in helps["episodes"]


def test_seed_lists_and_counts():
    assert parse_seed_list("1000-1003") == [1000, 1001, 1002, 1003]
    assert parse_seed_list("3,5,7") == [3, 5, 7]
    assert parse_seed_list("9") == [9]
    for bad in ("5-3", "a-b", "1,x", "-4"):
        with pytest.raises(ValueError, match="--seed-list"):
            parse_seed_list(bad)
    with pytest.raises(argparse.ArgumentTypeError):
        positive("0")


def test_a_bad_seed_count_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["evaluate", "uniform", "--seeds", "1-4"])
    assert stop.value.code == 2
    assert "--seeds" in capsys.readouterr().err
