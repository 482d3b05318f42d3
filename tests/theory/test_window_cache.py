"""The disk cache of the n-cluster window tables trusts a file only after checking it.

Every fault (an array altered after it was written, entries out of range or of another
dtype behind a recomputed digest, another table's file copied over this one's, garbage
bytes, a FIFO, a symlink to ``/dev/zero``) goes through the loader and through
``nasch theory cluster``: one warning line names the file, the file is renamed
``NAME.bad-<time>`` (never read, never deleted), the table is enumerated again and stored,
and the result is the fresh one's. The case is the one of the report: vmax=1, p=0.3, n=3
at c=0.3, flow 0.1791 (the altered table gave 0.1577 with a residual of 3e-16).
"""

from __future__ import annotations

import json
import os
import shutil
import threading
from pathlib import Path

import numpy as np
import pytest

from nasch.cli import main
from nasch.theory import _densities, _windows, cluster
from nasch.theory._cluster_system import cluster_system
from nasch.theory._window_cache import digest

N, VMAX, P, C = 3, 1, 0.3, 0.3
TABLES = {
    "W": ("cluster-W", _windows.transition_entries),
    "Wstate": ("cluster-Wstate", _windows.transition_entries_by_state),
}


def _forget() -> None:
    """Drop every table and solution held in memory, as a new process would have none."""
    for _, load in TABLES.values():
        load.cache_clear()
    cluster_system.cache_clear()
    _densities._kept_rungs.cache_clear()


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv("NASCH_CACHE_DIR", str(tmp_path))
    _forget()
    yield tmp_path
    _forget()


def _path(cache: Path, table: str = "W", n: int = N) -> Path:
    stem = TABLES[table][0]
    return cache / f"{stem}-v{_windows.FORMAT_VERSION}-R2341-vmax{VMAX}-n{n}.npz"


def _flow() -> float:
    return cluster(VMAX, P, C, n=N).flow


@pytest.fixture
def right(cache) -> float:
    """The flow from tables just enumerated (and stored in ``cache``, sound)."""
    flow = _flow()
    _forget()
    return flow


def _entries(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as data:
        return {name: data[name] for name in data.files}


def _rewrite(path: Path, change, *, sign: bool) -> None:
    """Change the table's arrays in place; with ``sign`` the digest is recomputed, as by
    someone who knows the format (then only the checks of values can tell)."""
    entries = _entries(path)
    table = {k: v for k, v in entries.items() if not k.startswith("__")}
    change(table)
    if sign:
        entries["__sha256__"] = np.array(digest(str(entries["__key__"]), table))
    np.savez(path, **{**entries, **table})


def _fewer_brakes(t):
    t["braked"] = np.where(t["random"] > 0, 0, t["braked"]).astype(t["braked"].dtype)


def _out_of_range(t):
    t["target"] = t["target"].copy()
    t["target"][0] = 10**6


def _negative(t):
    t["window"] = t["window"].copy()
    t["window"][-1] = -1


def _wide(t):
    t["target"] = t["target"].astype(np.int64)


def _short(t):
    for k in t:
        t[k] = t[k][:-1]


FAULTS = {
    "altered": lambda p, o: _rewrite(p, _fewer_brakes, sign=False),
    "altered-signed": lambda p, o: _rewrite(p, _fewer_brakes, sign=True),
    "out-of-range-signed": lambda p, o: _rewrite(p, _out_of_range, sign=True),
    "negative-signed": lambda p, o: _rewrite(p, _negative, sign=True),
    "wide-dtype-signed": lambda p, o: _rewrite(p, _wide, sign=True),
    "one-image-short-signed": lambda p, o: _rewrite(p, _short, sign=True),
    "another-table": lambda p, o: shutil.copyfile(o, p),
    "garbage": lambda p, o: p.write_bytes(b"PK\x03\x04 not a zip archive at all"),
    "truncated": lambda p, o: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]),
    "empty": lambda p, o: p.write_bytes(b""),
    "pickled": lambda p, o: _pickled(p),
}


def _pickled(path: Path) -> None:
    with path.open("wb") as fh:
        np.save(fh, np.array([object()]), allow_pickle=True)


def _damage(cache: Path, fault: str) -> Path:
    """Build the n=3 table (and the n=2 one, to copy), then damage the n=3 file."""
    _windows.transition_entries(2, VMAX, "R2341")
    _windows.transition_entries(N, VMAX, "R2341")
    path = _path(cache)
    FAULTS[fault](path, _path(cache, n=2))
    _forget()
    return path


def _one_warning(err: str, path: Path) -> str:
    lines = [line for line in err.splitlines() if "damaged cache file" in line]
    assert len(lines) == 1, err
    assert lines[0].startswith(f"nasch: damaged cache file {path} (")
    assert lines[0].endswith("; enumerating the windows again")
    assert "Traceback" not in err
    return lines[0]


def _set_aside(cache: Path, path: Path) -> list[Path]:
    return sorted(cache.glob(path.name + ".bad-*"))


@pytest.mark.parametrize("fault", FAULTS)
def test_a_damaged_table_is_set_aside_and_enumerated_again(cache, capsys, right, fault):
    path = _damage(cache, fault)
    assert _flow() == right
    _one_warning(capsys.readouterr().err, path)
    assert len(_set_aside(cache, path)) == 1
    # The table stored in its place is trusted from now on: no warning, the same flow.
    _forget()
    assert _flow() == right
    assert "damaged" not in capsys.readouterr().err


def test_the_reasons_say_what_is_wrong(cache, capsys, right):
    reasons = {}
    for fault in ("altered", "out-of-range-signed", "wide-dtype-signed", "another-table"):
        path = _damage(cache, fault)
        _windows.transition_entries(N, VMAX, "R2341")
        reasons[fault] = _one_warning(capsys.readouterr().err, path)
        _forget()
    assert "does not match its SHA-256" in reasons["altered"]
    assert "a target outside [0, 8)" in reasons["out-of-range-signed"]
    assert "target is int64" in reasons["wide-dtype-signed"]
    assert "the file of another table" in reasons["another-table"]


def test_every_file_records_its_key_and_digest(cache):
    _windows.transition_entries(N, VMAX, "R2341")
    entries = _entries(_path(cache))
    key = str(entries.pop("__key__"))
    assert key == f"nasch n-cluster W, format {_windows.FORMAT_VERSION}, R2341, vmax=1, n=3"
    assert str(entries.pop("__sha256__")) == digest(key, entries)
    assert sorted(entries) == ["braked", "random", "target", "window"]


def test_the_cli_gives_the_right_flow_from_a_tampered_cache(cache, capsys, right):
    argv = ["theory", "cluster", "--vmax", "1", "--p", "0.3", "--n", "3", "--density", "0.3"]
    path = _damage(cache, "altered")
    assert main([*argv, "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["flow"] == right
    _one_warning(captured.err, path)


def test_a_tampered_table_by_state_is_set_aside(cache, capsys):
    law = (0.5, 0.3)  # vmax=1 VDR: R1234 only
    want = cluster(VMAX, law, C, n=N, ordering="R1234").flow
    path = cache / f"cluster-Wstate-v{_windows.FORMAT_VERSION}-R1234-vmax1-n3.npz"
    _rewrite(path, _fewer_brakes, sign=True)  # signed, but not the images' own counts
    _forget()
    assert cluster(VMAX, law, C, n=N, ordering="R1234").flow == want
    assert "do not add up to the images' own" in _one_warning(capsys.readouterr().err, path)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_set_aside_not_read(cache, capsys, right):
    path = _path(cache)
    path.unlink()
    os.mkfifo(path)
    done = []
    reader = threading.Thread(target=lambda: done.append(_flow()), daemon=True)
    reader.start()
    reader.join(60)
    if reader.is_alive():  # blocked in open(): unblock it, then fail
        os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
        pytest.fail("the cache opened a FIFO and blocked")
    assert done == [right]
    assert "a FIFO, not a file" in _one_warning(capsys.readouterr().err, path)
    (aside,) = _set_aside(cache, path)
    assert not aside.is_file() and path.is_file()


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero here")
def test_a_symlink_to_dev_zero_is_set_aside_not_read(cache, capsys, right):
    path = _path(cache)
    path.unlink()
    path.symlink_to("/dev/zero")
    assert _flow() == right
    assert "a symbolic link, not a file" in _one_warning(capsys.readouterr().err, path)
    (aside,) = _set_aside(cache, path)
    assert aside.is_symlink() and path.is_file() and not path.is_symlink()


def test_an_unwritable_cache_costs_time_not_correctness(cache, capsys, right, monkeypatch):
    path = _damage(cache, "altered")

    def refuse(*args, **kwargs):
        raise PermissionError("read-only")

    monkeypatch.setattr(Path, "rename", refuse)
    monkeypatch.setattr("nasch.theory._window_cache.atomic_write", refuse)
    assert _flow() == right
    line = _one_warning(capsys.readouterr().err, path)
    assert "could not be moved aside (PermissionError)" in line
