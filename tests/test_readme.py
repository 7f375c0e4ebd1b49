"""Every example of the README and of docs/ runs, as written, in a scratch folder.

The README's two set-up commands are checked as CI runs them: the test command is exactly what
``.ci/run`` executes (and CI executing it is the check), the main command's ``handling`` part runs
here on the installed package. Every other ``sh`` block runs line by line with bash, every
``python`` block is executed, and a ``toml`` block whose first line is ``# NAME`` is written to
NAME first, for the commands after it.
"""

import os
import pathlib
import re
import shlex
import subprocess
import sys

import pytest

from handling.cli import build_parser

ROOT = pathlib.Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.MULTILINE | re.DOTALL)
SETUP = "## Set-up: two commands"


def blocks(path):
    """(section, language, text) of every fenced block of a document, in order."""
    text = path.read_text(encoding="utf-8")
    found = []
    for match in FENCE.finditer(text):
        section = text.rfind("\n## ", 0, match.start())
        heading = text[section + 1:text.index("\n", section + 1)] if section >= 0 else ""
        found.append((heading, match.group(1), match.group(2)))
    return found


def test_ci_runs_the_readme_test_command():
    ci_command = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.strip()][-1]
    setup = [text.strip() for heading, language, text in blocks(ROOT / "README.md") if heading == SETUP]
    assert len(setup) == 2 and setup[1] == ci_command


def test_readme_main_command_runs(tmp_path):
    line = next(text.strip() for heading, _, text in blocks(ROOT / "README.md") if heading == SETUP)
    command = shlex.split(line.split(".venv/bin/handling", 1)[1])
    assert build_parser().parse_args(command).command == "trim"
    run = subprocess.run([sys.executable, "-m", "handling", *command], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    assert "8RWTV" in run.stdout and "Traceback" not in run.stderr


def _environment(tmp_path):
    """PATH with this interpreter's scripts first, and nothing of the source tree on the path: the
    README's commands run as after ``pip install .`` (the studies as ``handling_analysis``)."""
    links = tmp_path / "_path"
    links.mkdir()  # empty: PYTHONPATH names no folder of the checkout
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(links))
    env["PATH"] = os.pathsep.join([str(pathlib.Path(sys.executable).parent), env.get("PATH", "")])
    return env


EXAMPLES = [(path.name, index, heading, language, text)
            for path in DOCUMENTS for index, (heading, language, text) in enumerate(blocks(path))
            if heading != SETUP]


def test_every_document_block_is_of_a_kind_that_runs():
    assert EXAMPLES, "the README has examples"
    for name, index, heading, language, text in EXAMPLES:
        assert language in ("sh", "python", "toml"), f"{name} block {index} ({heading}): ```{language}"
        if language == "toml":
            assert text.startswith("# "), f"{name} block {index}: a TOML example names its file on its first line"


#: what only a shell does (pipes, redirections, variables, globs, several commands)
SHELL = re.compile(r"[|<>;&$`*?]")


def _run_in_process(argv, folder, capsys, where):
    from handling.cli import main

    previous = os.getcwd()
    os.chdir(folder)
    try:
        status = main(argv)
    finally:
        os.chdir(previous)
    err = capsys.readouterr().err
    assert status == 0, f"{where}\n{err[-2000:]}"
    assert "Traceback" not in err, where


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("readme")


@pytest.mark.parametrize("name, index, heading, language, text", EXAMPLES,
                         ids=[f"{e[0]}-{e[1]}-{e[3]}" for e in EXAMPLES])
def test_every_example_runs(scratch, name, index, heading, language, text, capsys):
    """In document order, in one scratch folder (a block may use the files an earlier one wrote)."""
    env = _environment(scratch) if not (scratch / "_path").exists() else None
    env = env or dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(scratch / "_path"),
                      PATH=os.pathsep.join([str(pathlib.Path(sys.executable).parent), os.environ.get("PATH", "")]))
    if language == "toml":
        target = scratch / text.splitlines()[0][2:].strip()
        target.write_text(text, encoding="utf-8")
        return
    if language == "python":
        previous = os.getcwd()
        os.chdir(scratch)
        try:
            exec(compile(text, f"{name} block {index}", "exec"), {"__name__": "__readme__"})
        finally:
            os.chdir(previous)
        return
    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        words = shlex.split(line, comments=True)
        if words[0] == "handling" and not SHELL.search(line.split(" #", 1)[0]):
            # the console script is handling.cli.main:main: called here in the scratch folder, as the
            # shell would run it (tests/test_cli.py runs the real script in its own process)
            _run_in_process(words[1:], scratch, capsys, f"{name} block {index}: {line}")
            continue
        run = subprocess.run(["bash", "-c", line], cwd=scratch, env=env, capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, f"{name} block {index}: {line}\n{run.stderr[-2000:]}"
        assert "Traceback" not in run.stderr, line
