"""One option, one meaning, one unit: every subcommand's parser walked against the command line's
vocabulary (handling.cli.vocabulary), and the README's table checked to be that vocabulary."""

import argparse
import pathlib
import re

from handling.cli.main import build_parser
from handling.cli.vocabulary import VOCABULARY

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _options():
    """``{option: [(command, takes a value, help)]}`` of every visible option of every subcommand."""
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    found: dict = {}
    for name, sub in commands.choices.items():
        for action in sub._actions:
            if action.help == argparse.SUPPRESS or isinstance(action, argparse._HelpAction):
                continue
            for option in action.option_strings:
                if option.startswith("--"):
                    found.setdefault(option, []).append((name, action.nargs != 0, action.help or ""))
    return found


def _mentions(help_text: str, words: str) -> bool:
    if words in ("s", "m"):  # a unit letter on its own (", s", " m,", "m/s" does not count for m)
        return re.search(rf"(?<![A-Za-z/]){words}(?![A-Za-z/^])", help_text) is not None
    return words.lower() in help_text.lower()


def test_every_option_of_every_command_is_in_the_vocabulary_with_one_kind_and_its_unit():
    options = _options()
    assert set(options) == set(VOCABULARY), (
        f"not in handling.cli.vocabulary: {sorted(set(options) - set(VOCABULARY))}; "
        f"in it but in no command: {sorted(set(VOCABULARY) - set(options))}")
    for option, uses in options.items():
        term = VOCABULARY[option]
        for command, takes_value, help_text in uses:
            assert takes_value == term.value, f"{command} {option}: {'takes a value' if takes_value else 'is a flag'}"
            if term.mention is not None:
                assert _mentions(help_text, term.mention), f"{command} {option}: its help does not say {term.mention!r}"


def test_the_readme_table_is_the_vocabulary():
    text = (ROOT / "README.md").read_text()
    rows = re.findall(r"^\| `(--[a-z-]+)` \| (.+?) \| (.*?) \|$", text, flags=re.M)
    table = {option: (meaning, unit) for option, meaning, unit in rows}
    assert table == {option: (term.meaning, term.unit or "") for option, term in VOCABULARY.items()}


def test_the_check_can_fail():
    """A help text without its unit, and a flag that takes a value elsewhere, are caught."""
    assert not _mentions("vehicle speed V", "m/s") and _mentions("vehicle speed V, m/s", "m/s")
    assert not _mentions("speed, m/s", "m") and _mentions("turn radius R, m (+ left)", "m")
    assert not _mentions("a step size", "s") and _mentions("simulated time, s (default", "s")


def test_every_command_takes_a_list_of_vehicles():
    """``--vehicle`` is one option everywhere: a comma-separated list (handling.cli.arguments.vehicle_list)."""
    from handling.cli.arguments import vehicle_list

    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    takes = {name: next((a for a in sub._actions if "--vehicle" in a.option_strings), None)
             for name, sub in commands.choices.items()}
    with_vehicle = {name for name, action in takes.items() if action is not None}
    assert {"trim", "simulate", "stability", "equilibria", "traction", "performance", "limits", "report",
            "frequency-response"} <= with_vehicle
    for name in with_vehicle:
        assert takes[name].type is vehicle_list, f"{name} --vehicle is not a list"
    assert vehicle_list(" 8rwtv, sswv") == ["8rwtv", "sswv"]
    try:
        vehicle_list("8rwtv,,sswv")
    except argparse.ArgumentTypeError as error:
        assert "empty vehicle name" in str(error)
    else:
        raise AssertionError("an empty name in the list was accepted")
