"""The notice while numba compiles: one line before, one after, never for a cache load.

The suite runs with the notice off (``tests/conftest.py``); these tests turn it on.
"""

from __future__ import annotations

import contextlib
import logging
import os
import subprocess
import sys

import numba
import pytest

import nasch._pacing
from nasch._compiling import NOTICE_ENV, compile_notice
from nasch.cli import main

NOTICE = "compiling the simulation kernels (first run only, about"


@pytest.fixture
def notice_on(monkeypatch):
    monkeypatch.setenv(NOTICE_ENV, "1")


def _fresh():
    """A function that compiles on its first call (no disk cache)."""

    @numba.njit
    def twice(x):
        return 2 * x

    return twice


def test_a_compilation_is_announced_once_before_and_once_after(notice_on, caplog):
    f = _fresh()
    with caplog.at_level(logging.WARNING, logger="nasch.compile"):
        with compile_notice("the test kernel", 3):
            assert f(2) == 4
            assert f(5) == 10  # compiled already: nothing more
    lines = [r.getMessage() for r in caplog.records if r.name == "nasch.compile"]
    assert len(lines) == 2, lines
    assert lines[0] == "compiling the test kernel (first run only, about 3 s)..."
    assert lines[1].startswith("compiled in ") and lines[1].endswith(" s")


def test_no_notice_without_a_compilation_or_when_switched_off(notice_on, caplog, monkeypatch):
    f = _fresh()
    f(1)
    with caplog.at_level(logging.WARNING, logger="nasch.compile"):
        with compile_notice("the test kernel", 3):
            f(3)  # a compiled signature: no event
        monkeypatch.setenv(NOTICE_ENV, "0")
        with compile_notice("the test kernel", 3):
            f(2.5)  # a new signature compiles, but the notice is off
    assert not [r for r in caplog.records if r.name == "nasch.compile"]


def _announcing(what, seconds):
    """compile_notice as on a cache miss: both lines, whether or not anything compiles."""

    @contextlib.contextmanager
    def fake(*_):
        log = logging.getLogger("nasch.compile")
        log.warning("compiling %s (first run only, about %.0f s)...", what, seconds)
        yield
        log.warning("compiled in 1.0 s")

    return fake


@pytest.mark.parametrize("quiet", [False, True])
def test_the_cli_prints_the_notice_prefixed_unless_quiet(quiet, capsys, monkeypatch):
    monkeypatch.setattr(nasch._pacing, "compile_notice", _announcing("the simulation kernels", 10))
    argv = ["simulate", "--vmax", "1", "--p", "0.5", "--length", "20", "--density", "0.5",
            "--steps", "20", "--warmup", "0", "--seed", "1", "--json"]  # fmt: skip
    assert main([*argv, "--quiet"] if quiet else argv) == 0
    err = capsys.readouterr().err
    if quiet:
        assert err == ""
    else:
        assert err.splitlines() == [
            f"nasch simulate: {NOTICE} 10 s)...",
            "nasch simulate: compiled in 1.0 s",
        ]


def test_a_cold_cache_announces_the_compilation_and_a_warm_one_does_not(tmp_path):
    """A real first run: a fresh numba cache, then the same command loading from it."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), **{NOTICE_ENV: "1"})
    cmd = [sys.executable, "-m", "nasch.cli", "spacetime", "--vmax", "1", "--p", "0.5",
           "--length", "20", "--density", "0.5", "--steps", "5", "--seed", "1"]  # fmt: skip

    def stderr() -> list[str]:
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
        return out.stderr.splitlines()

    cold = stderr()
    assert len(cold) == 2 and cold[0].startswith(f"nasch spacetime: {NOTICE}"), cold
    assert cold[1].startswith("nasch spacetime: compiled in "), cold
    assert stderr() == []
