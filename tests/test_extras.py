"""Optional dependencies: one line naming the extra, exit code 2, no traceback.

The commands and functions that need an optional dependency run in a fresh interpreter in
which the modules of ``NASCH_HIDE`` cannot be imported, as if they were not installed (a
finder placed first on ``sys.meta_path``), so this environment, which has them all, stands
in for one with the core dependencies only. ``.ci/packaging`` checks the same in a real
virtual environment with only the core dependencies installed.
"""

from __future__ import annotations

import ast
import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import nasch
import nasch.cli.exact
from nasch._extras import (
    OPTIONAL,
    MissingExtraError,
    missing_message,
    needs_extra,
    optional_module,
    require,
)
from nasch.cli import main

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path(nasch.__file__).parent
ALL = tuple(sorted(OPTIONAL))
CORE = {"numpy", "scipy", "numba"}

#: Run first in the fresh interpreter: the modules in NASCH_HIDE are not found.
HIDE = """
import os
import sys

hidden = set(os.environ["NASCH_HIDE"].split(","))


class NotInstalled:
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in hidden:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


sys.meta_path.insert(0, NotInstalled())
"""
#: ``python -m nasch ARGS``.
CLI = "import runpy\nrunpy.run_module('nasch', run_name='__main__', alter_sys=True)\n"
#: Executes the statements in argv[1]; prints the ImportError they raise, as JSON.
API = """
import json
try:
    exec(sys.argv[1])
except ImportError as exc:
    outcome = [type(exc).__name__, isinstance(exc, ModuleNotFoundError), exc.name, str(exc)]
else:
    outcome = None
print(json.dumps(outcome))
"""


def _run(hidden, code: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "NASCH_HIDE": ",".join(hidden)}
    return subprocess.run(
        [sys.executable, "-c", HIDE + code, *args],
        capture_output=True, text=True, env=env, cwd=cwd, timeout=300,
    )  # fmt: skip


RING = ["--vmax", "1", "--p", "0.5", "--length", "100", "--density", "0.5", "--seed", "1"]
SWEEP = ["sweep", "--kind", "mf", "--vmax", "1", "--density", "0.2"]
REPORT = ["reproduce", "--tiny", "--serial", "--out", "report"]
SPACETIME = ["spacetime", *RING, "--steps", "5", "--out", "st.png"]

#: (hidden modules, command line, the module the message names): every command with all the
#: extras missing, then each dependency that is imported later than the package that needs
#: it (in a function, at the end of a run). Each fails before it writes anything: the long
#: runs check at their start what they would import only at their end.
MISSING = [
    (ALL, [*SWEEP, "--serial", "--out", "t.csv"], "pandas"),
    (ALL, REPORT, "pandas"),
    (ALL, SPACETIME, "pandas"),  # nasch.figures takes sweep tables
    (ALL, ["simulate", *RING, "--steps", "100", "--progress"], "tqdm"),
    (["matplotlib"], SPACETIME, "matplotlib"),
    (["jinja2"], [*REPORT, "--no-progress"], "jinja2"),  # the page, rendered last
    (["tqdm"], [*SWEEP, "--serial", "--out", "t.csv"], "tqdm"),
    (["distributed"], [*SWEEP, "--no-progress", "--out", "t.csv"], "distributed"),
    (["pyarrow"], [*SWEEP, "--serial", "--out", "t.parquet"], "pyarrow"),  # written last
]


@pytest.mark.parametrize(
    ("hidden", "argv", "module"),
    MISSING,
    ids=[f"{'all' if h is ALL else h[0]}-{' '.join(a[:1] + a[-2:])}" for h, a, _ in MISSING],
)
def test_a_command_names_the_extra_it_needs(tmp_path, hidden, argv, module):
    out = _run(hidden, CLI, *argv, cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    line = f"nasch {argv[0]} needs {module}: pip install 'nasch[all]'\n"
    assert out.stderr == line  # one line, no traceback
    assert out.stdout == ""
    assert list(tmp_path.iterdir()) == []  # no output, cache or report directory


@pytest.mark.parametrize(
    "argv",
    [
        ["--version"],
        ["simulate", *RING, "--steps", "100", "--json"],
        ["exact", "--vmax", "2", "--p", "0.5", "--length", "6", "--cars", "2", "--json"],
        ["theory", "mf", "--vmax", "2", "--p", "0.5", "--density", "0.2", "--json"],
    ],
    ids=lambda argv: argv[0],
)
def test_the_core_commands_need_no_extra(tmp_path, argv):
    # With every extra hidden: what the core dependencies alone must run.
    out = _run(ALL, CLI, *argv, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "needs" not in out.stderr
    if argv[0] == "--version":
        assert out.stdout == f"nasch {nasch.__version__}\n"
    else:
        assert json.loads(out.stdout)


SERIAL_SWEEP = "run_sweep(grid('mf', 1, 0.5, [0.2]), client='serial', progress=False)"

#: (hidden modules, statements, (module, message) of the ImportError, or None: they run).
API_CASES = [
    (ALL, "import nasch.sweeps", ("pandas", "nasch.sweeps")),
    (ALL, "import nasch; nasch.sweeps", ("pandas", "nasch.sweeps")),
    (ALL, "from nasch.sweeps import run_sweep", ("pandas", "nasch.sweeps")),
    (ALL, "import nasch.figures", ("pandas", "nasch.figures")),
    (ALL, "import nasch.report", ("pandas", "nasch.report")),
    (
        ALL,
        "from nasch.simulate import simulate; "
        "simulate(1, 0.5, length=50, cars=5, steps=10, progress=True)",
        ("tqdm", "progress=True"),
    ),
    (
        ["distributed"],
        "from nasch.sweeps import grid, run_sweep; "
        "run_sweep(grid('mf', 1, 0.5, [0.2]), progress=False)",
        ("distributed", "nasch.sweeps on Dask"),
    ),
    (["distributed"], f"from nasch.sweeps import grid, run_sweep; {SERIAL_SWEEP}", None),
    (
        ["tqdm"],
        f"from nasch.sweeps import grid, run_sweep; {SERIAL_SWEEP}",
        ("tqdm", "nasch.sweeps.run_sweep"),
    ),
]


@pytest.mark.parametrize(
    ("hidden", "code", "expected"),
    API_CASES,
    ids=[f"{'all' if h is ALL else h[0]}-{c[-40:]}" for h, c, _ in API_CASES],
)
def test_the_python_api_raises_an_import_error_naming_the_extra(tmp_path, hidden, code, expected):
    out = _run(hidden, API, code, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    outcome = json.loads(out.stdout.splitlines()[-1])
    if expected is None:
        assert outcome is None
        return
    module, what = expected
    assert outcome == ["MissingExtraError", True, module, missing_message(what, module)]


def test_missing_message_names_the_module_and_the_extra():
    assert missing_message("nasch sweep", "pandas") == (
        "nasch sweep needs pandas: pip install 'nasch[all]'"
    )


def test_needs_extra_translates_only_a_missing_optional_module():
    with pytest.raises(MissingExtraError, match=r"^f needs tqdm: pip install 'nasch\[all\]'$"):
        with needs_extra("f"):
            raise ModuleNotFoundError("No module named 'tqdm'", name="tqdm")
    # A missing submodule of an installed package, or a module that is no extra: a bug.
    for name in ("pandas.nope", "numpy", None):
        with pytest.raises(ModuleNotFoundError) as info:
            with needs_extra("f"):
                raise ModuleNotFoundError("missing", name=name)
        assert type(info.value) is ModuleNotFoundError and info.value.name == name
    # Nested: the outermost block names what the user called.
    with pytest.raises(MissingExtraError, match=r"^outer needs pandas") as info:
        with needs_extra("outer"), needs_extra("inner"):
            raise ModuleNotFoundError("No module named 'pandas'", name="pandas")
    assert isinstance(info.value, ImportError) and info.value.name == "pandas"
    require("f", "json", "pandas")  # installed here: nothing happens


def test_optional_module():
    assert optional_module(ModuleNotFoundError(name="dask")) == "dask"
    assert optional_module(ModuleNotFoundError(name="dask.dataframe")) is None
    assert optional_module(ImportError("cannot import name", name="pandas")) is None


@pytest.mark.parametrize(
    ("name", "code"),
    [("pandas", 2), ("pandas.nope", None), ("numbax", None)],
)
def test_main_catches_only_a_missing_optional_module(monkeypatch, capsys, name, code):
    def missing(args):
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)

    monkeypatch.setattr(nasch.cli.exact, "run", missing)
    argv = ["exact", "--vmax", "1", "--p", "0.5", "--length", "4", "--cars", "1"]
    if code is None:
        # Not an extra: a bug or a broken installation keeps its traceback.
        with pytest.raises(ModuleNotFoundError):
            main(argv)
        return
    assert main(argv) == code
    assert capsys.readouterr().err == "nasch exact needs pandas: pip install 'nasch[all]'\n"


def _requirement_modules(requirement: str) -> set[str]:
    """Top-level modules of a requirement like ``dask[distributed]>=2024.1``: the
    distribution's own (its name, lowercase) and those of its extras."""
    name = re.match(r"[A-Za-z0-9_.-]+", requirement)[0].lower()
    extras = re.search(r"\[([^]]*)\]", requirement)
    return {name, *(e.strip() for e in (extras[1].split(",") if extras else ()))}


def test_the_mapping_is_the_all_extra_of_pyproject():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extra = project["optional-dependencies"]["all"]
    assert set().union(*map(_requirement_modules, extra)) == set(OPTIONAL)
    assert set(OPTIONAL.values()) == {"all"}
    assert {_requirement_modules(r).pop() for r in project["dependencies"]} == CORE


def test_every_third_party_import_is_a_core_or_an_optional_dependency():
    imported: set[str] = set()
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 40  # the whole package is scanned
    for path in files:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                imported.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                imported.add(node.module.split(".")[0])
    third_party = imported - set(sys.stdlib_module_names) - {"nasch"}
    assert third_party - CORE <= set(OPTIONAL), "a new dependency: add it to nasch._extras"
    assert {"pandas", "matplotlib", "distributed"} <= third_party  # the scan sees imports
