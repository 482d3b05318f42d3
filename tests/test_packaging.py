"""The sdist and the wheel that ``python -m build`` makes, and the files beside the code.

The build runs on a copy of the source tree (the working tree is shared; setuptools writes
into the tree it builds) without isolation, with this environment's setuptools, so it needs
no network: the sdist first, then the wheel from the unpacked sdist, as ``python -m build``
does, so a file the sdist lacks also breaks the wheel. The default test checks what they
contain and declare; the slow one installs the wheel and the sdist into a fresh virtual
environment (pip fetches the core dependencies from PyPI or its cache) and runs the command.
``.ci/packaging`` does the same with an isolated build.
"""

from __future__ import annotations

import email.parser
import json
import re
import shutil
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from pathlib import Path

import pytest

import nasch

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
VERSION = PYPROJECT["project"]["version"]
#: What tools and runs leave in the tree (as in .gitignore), not copied: at the top only ...
TOP_LEFT_BEHIND = {".git", ".venv", "build", "dist", "report", ".nasch-cache"}
#: ... and anywhere.
LEFT_BEHIND = shutil.ignore_patterns(
    "__pycache__", "*.egg-info", ".pytest_cache", ".ruff_cache", ".hypothesis", ".coverage*",
    "*.py[cod]", "*.nbi", "*.nbc",
)  # fmt: skip
#: Files planted in the copy, as a test run and numba's compile cache leave them.
PLANTED = (
    "src/nasch/engine/__pycache__/driver.run-1.py311.nbi",
    "src/nasch/engine/__pycache__/driver.run-1.py311.1.nbc",
    "src/nasch/__pycache__/params.cpython-311.pyc",
    "tests/__pycache__/conftest.cpython-311.pyc",
)


def _ignore(directory: str, names: list[str]) -> set[str]:
    top = TOP_LEFT_BEHIND.intersection(names) if Path(directory) == ROOT else set()
    return top | LEFT_BEHIND(directory, names)


def _files(top: Path) -> set[str]:
    """Every file under ``top``, as a POSIX path relative to it."""
    return {p.relative_to(top).as_posix() for p in top.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def dists(tmp_path_factory):
    """``(files of the copied tree, wheel, sdist)``, built from the copy with files planted."""
    tmp = tmp_path_factory.mktemp("packaging")
    source = tmp / "source"
    shutil.copytree(ROOT, source, ignore=_ignore)
    expected = _files(source)
    for name in PLANTED:
        (source / name).parent.mkdir(parents=True, exist_ok=True)
        (source / name).write_bytes(b"not to be shipped")
    out = subprocess.run(
        [sys.executable, "-m", "build", "--no-isolation", "--outdir", str(tmp / "dist"),
         str(source)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    built = sorted(p.name for p in (tmp / "dist").iterdir())
    assert built == [f"nasch-{VERSION}-py3-none-any.whl", f"nasch-{VERSION}.tar.gz"]
    return expected, tmp / "dist" / built[0], tmp / "dist" / built[1]


def test_the_versions_agree():
    assert nasch.__version__ == VERSION
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.search(r'^version: "?([^"\n]+)"?$', cff, re.MULTILINE)[1] == VERSION
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert "\n## [Unreleased]\n" in changelog
    assert re.search(rf"^## \[{re.escape(VERSION)}\] - \d{{4}}-\d\d-\d\d$", changelog, re.M)


def test_license_and_citation_say_what_pyproject_says():
    assert PYPROJECT["project"]["license"] == "BSD-3-Clause"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License\n\nCopyright (c) 2026, The nasch developers\n")
    assert "3. Neither the name of the copyright holder" in text
    cff = (ROOT / "CITATION.cff").read_text()
    assert "cff-version: 1.2.0\n" in cff and "license: BSD-3-Clause\n" in cff
    assert 'title: "The Nagel-Schreckenberg model revisited"' in cff
    assert "arXiv:cond-mat/9902170" in cff and "10.1007/s100510050888" in cff


def test_the_wheel_holds_the_package_and_its_data(dists):
    files, wheel, _ = dists
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        metadata = zf.read(f"nasch-{VERSION}.dist-info/METADATA").decode()
        entry_points = zf.read(f"nasch-{VERSION}.dist-info/entry_points.txt").decode()
        license_text = zf.read(f"nasch-{VERSION}.dist-info/licenses/LICENSE")
    # Every file of the package, .py or not (py.typed, and any file read at run time).
    package = {name.removeprefix("src/") for name in files if name.startswith("src/nasch/")}
    assert "nasch/py.typed" in package and "nasch/engine/_jit.py" in package
    assert {n for n in names if not n.startswith(f"nasch-{VERSION}.dist-info/")} == package
    assert license_text == (ROOT / "LICENSE").read_bytes()
    assert "[console_scripts]\nnasch = nasch.cli:main\n" in entry_points
    _check_metadata(email.parser.Parser().parsestr(metadata))


def _check_metadata(meta) -> None:
    project = PYPROJECT["project"]
    assert (meta["Name"], meta["Version"]) == ("nasch", VERSION)
    assert meta["License-Expression"] == "BSD-3-Clause"
    assert meta.get_all("License-File") == ["LICENSE"]
    assert meta["Requires-Python"] == ">=3.11"
    assert meta["Author"] == "The nasch developers"
    assert meta["Summary"] == project["description"]
    assert meta["Description-Content-Type"] == "text/markdown"
    # The core needs NumPy, SciPy and numba only; everything else is in an extra.
    requires = meta.get_all("Requires-Dist")
    core = [r for r in requires if ";" not in r]
    assert core == project["dependencies"]
    assert [re.match(r"[a-z]+", r)[0] for r in core] == ["numpy", "scipy", "numba"]
    assert meta.get_all("Provides-Extra") == ["all", "dev"]
    for extra, listed in project["optional-dependencies"].items():
        assert [r.split(";")[0] for r in requires if f'extra == "{extra}"' in r] == listed
    classifiers = meta.get_all("Classifier")
    assert classifiers == project["classifiers"]
    for wanted in (
        "Intended Audience :: Science/Research",
        "Operating System :: OS Independent",
        "Programming Language :: Python :: 3.11",
        "Programming Language :: Python :: 3.12",
        "Programming Language :: Python :: 3.13",
        "Topic :: Scientific/Engineering :: Physics",
        "Typing :: Typed",
    ):
        assert wanted in classifiers
    assert any(c.startswith("Development Status :: ") for c in classifiers)
    # The license is the SPDX expression; setuptools refuses a license classifier beside it.
    assert not any(c.startswith("License :: ") for c in classifiers)
    urls = dict(u.split(", ", 1) for u in meta.get_all("Project-URL"))
    assert sorted(urls) == ["Changelog", "Documentation", "Homepage", "Issues"]
    assert all(u.startswith(urls["Homepage"] + "/") for k, u in urls.items() if k != "Homepage")
    assert "Nagel-Schreckenberg" in meta["Keywords"].split(",")
    assert meta.get_payload().startswith("# nasch\n")  # the README is the long description


def test_the_sdist_holds_tests_docs_and_the_project_files(dists):
    files, _, sdist = dists
    with tarfile.open(sdist) as tf:
        names = {m.name.removeprefix(f"nasch-{VERSION}/") for m in tf.getmembers() if m.isfile()}
    for name in ("LICENSE", "CITATION.cff", "CHANGELOG.md", "README.md", "pyproject.toml"):
        assert name in names
    shipped = [n for n in files if n.split("/")[0] in ("src", "tests", "docs", "benchmarks")]
    assert {"tests/golden/outputs.json", "docs/architecture.md", "tests/conftest.py"} <= names
    assert sorted(set(shipped) - names) == []
    assert not any(n.endswith((".nbi", ".nbc", ".pyc")) for n in names)  # PLANTED left out


@pytest.mark.slow
def test_wheel_and_sdist_install_into_a_clean_venv_and_run(dists, tmp_path):
    # Needs PyPI or pip's cache for NumPy, SciPy and numba (and setuptools for the sdist).
    _, wheel, sdist = dists
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python, nasch_cmd = venv / "bin" / "python", venv / "bin" / "nasch"
    pip = [str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check"]
    subprocess.run([*pip, str(wheel)], check=True, timeout=900)

    def run(*args: str) -> subprocess.CompletedProcess:
        # cwd is not the source tree: the installed package must be what runs.
        return subprocess.run(args, capture_output=True, text=True, cwd=tmp_path, timeout=600)

    assert run(str(python), "-c", "import pandas").returncode != 0  # only the core here
    assert run(str(nasch_cmd), "--version").stdout == f"nasch {VERSION}\n"
    ring = ["--vmax", "1", "--p", "0.5", "--length", "100", "--density", "0.5", "--steps", "100"]
    out = run(str(nasch_cmd), "simulate", *ring, "--seed", "1", "--json")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    # vmax = 1: J = (1 - sqrt(1 - 4 (1 - p) c (1 - c))) / 2 = 0.146 on a long ring.
    assert abs(result["flow"]["value"] - 0.1464) < 0.02
    out = run(str(nasch_cmd), "sweep", "--kind", "mf", "--density", "0.2", "--out", "t.csv")
    assert (out.returncode, out.stderr) == (
        2,
        "nasch sweep needs pandas: pip install 'nasch[all]'\n",
    )
    # The sdist over it (built in pip's isolated environment), run as python -m nasch.
    subprocess.run([*pip, "--force-reinstall", "--no-deps", str(sdist)], check=True, timeout=900)
    out = run(str(python), "-m", "nasch", "simulate", *ring, "--seed", "1", "--json")
    assert json.loads(out.stdout)["flow"] == result["flow"]
