"""Damaged cache files are moved aside and recomputed; a resumed table equals a fresh one.

Every fault (garbage bytes, a truncated or empty file, valid JSON of the wrong shape, the
file of another point copied over this one's) goes through :func:`run_sweep` and through
``nasch sweep``: one warning line names the file, the file is renamed ``NAME.bad-<time>``,
the point is computed again and the table is the fresh run's. A file that cannot be written
(a full disk, a read-only filesystem) or followed (a symlink loop) is one line naming it and
its errno, exit code 1, and the next run finishes the work; the temporary files of a killed
run are removed by the next one, those of a live run kept. The points are mean-field
theory at vmax=1 (a closed form: bit-identical whether solved alone or along a curve) and
one tiny simulation with a tuple option (``observables``).
"""

from __future__ import annotations

import csv
import errno
import hashlib
import io
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from nasch import __version__
from nasch._io import STALE_SECONDS, ReadError, WriteError, _writer
from nasch.cli import main
from nasch.params import ParameterError
from nasch.sweeps import Point, PointCache, grid, run_sweep

SIM = {"length": 30, "steps": 20, "warmup": 10, "replicas": 1, "observables": ("flow", "headway")}
POINTS = [*grid("mf", 1, 0.5, [0.2, 0.4, 0.6]), Point("simulate", 2, 0.5, 0.3, SIM)]
MF, SIMULATE = POINTS[1], POINTS[3]
KW = dict(client="serial", progress=False)


def _csv(table) -> str:
    return table.to_csv(index=False)


def _without_seconds(text: str) -> list[list[str]]:
    """The CSV's cells as written, less the ``seconds`` column (a compute time, which a
    point computed again cannot reproduce)."""
    rows = list(csv.reader(io.StringIO(text)))
    drop = rows[0].index("seconds")
    return [row[:drop] + row[drop + 1 :] for row in rows]


def _garbage(path: Path, other: Path) -> None:
    path.write_bytes(b"\xff\xfe\x00\x9c not text at all \x80")


def _truncated(path: Path, other: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _empty(path: Path, other: Path) -> None:
    path.write_bytes(b"")


def _json_list(path: Path, other: Path) -> None:
    path.write_text("[1, 2, 3]")


def _json_null(path: Path, other: Path) -> None:
    path.write_text("null")


def _no_row(path: Path, other: Path) -> None:
    payload = json.loads(path.read_text())
    payload["row"] = 5
    path.write_text(json.dumps(payload))


def _nested_row(path: Path, other: Path) -> None:
    payload = json.loads(path.read_text())
    payload["row"]["flow"] = {"value": 1.0}
    path.write_text(json.dumps(payload))


def _edited_point(path: Path, other: Path) -> None:
    """The header's key is right, but the point it records is not the key's."""
    payload = json.loads(path.read_text())
    payload["point"]["density"] = 0.9
    path.write_text(json.dumps(payload))


def _wrong_key(path: Path, other: Path) -> None:
    shutil.copyfile(other, path)


FAULTS = {
    "garbage": _garbage,
    "truncated": _truncated,
    "empty": _empty,
    "json-list": _json_list,
    "json-null": _json_null,
    "no-row": _no_row,
    "nested-row": _nested_row,
    "edited-point": _edited_point,
    "wrong-key": _wrong_key,
}


def _set_aside(path: Path) -> list[Path]:
    return sorted(path.parent.glob(f"{path.name}.bad-*"))


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    """A fresh run's cache directory and its table as CSV."""
    cache = tmp_path_factory.mktemp("fresh") / "cache"
    return cache, _csv(run_sweep(POINTS, cache_dir=cache, **KW))


@pytest.mark.parametrize("target", [MF, SIMULATE], ids=["mf", "simulate"])
@pytest.mark.parametrize("fault", FAULTS)
def test_a_damaged_file_is_set_aside_and_recomputed(fresh, tmp_path, capsys, fault, target):
    cache = tmp_path / "cache"
    shutil.copytree(fresh[0], cache)
    store = PointCache(cache, __version__)
    path, other = store.path(target, 0), store.path(POINTS[0], 0)
    FAULTS[fault](path, other)
    damaged = path.read_bytes()
    capsys.readouterr()
    table = run_sweep(POINTS, cache_dir=cache, **KW)
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and str(path) in err[0] and "damaged cache file" in err[0], err
    # Renamed, not deleted, and a good file of the point in its place.
    aside = _set_aside(path)
    assert len(aside) == 1 and aside[0].read_bytes() == damaged and aside[0].name in err[0]
    assert store.load(target, 0) is not None
    info = table.attrs["sweep"]
    assert (info["cached"], info["computed"]) == (len(POINTS) - 1, 1)
    assert _without_seconds(_csv(table)) == _without_seconds(fresh[1])
    # The next run reads the new file: no warning, nothing computed.
    again = run_sweep(POINTS, cache_dir=cache, **KW)
    assert capsys.readouterr().err == "" and again.attrs["sweep"]["computed"] == 0
    assert _csv(again) == _csv(table)


def _directory(path: Path, raw: bytes) -> None:
    path.mkdir()


def _fifo(path: Path, raw: bytes) -> None:
    os.mkfifo(path)  # reading it would block the sweep forever


def _link_to_dev_zero(path: Path, raw: bytes) -> None:
    path.symlink_to("/dev/zero")  # reading it would never end


def _link_to_a_good_file(path: Path, raw: bytes) -> None:
    good = path.with_name("elsewhere.json")
    good.write_bytes(raw)
    path.symlink_to(good.name)


@pytest.mark.parametrize(
    ("make", "what"),
    [
        (_directory, "a directory, not a file"),
        (_fifo, "a FIFO, not a file"),
        (_link_to_dev_zero, "a symbolic link, not a file"),
        (_link_to_a_good_file, "a symbolic link, not a file"),
    ],
)
def test_an_entry_that_is_no_plain_file_is_set_aside_unread(fresh, tmp_path, capsys, make, what):
    """Whatever stands where a point's file should be and is not a plain file (a directory,
    a FIFO, a link, even to a good file) is never opened: moved aside, and recomputed."""
    cache = tmp_path / "cache"
    shutil.copytree(fresh[0], cache)
    path = PointCache(cache, __version__).path(MF, 0)
    raw = path.read_bytes()
    path.unlink()
    make(path, raw)
    table = run_sweep(POINTS, cache_dir=cache, **KW)
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and str(path) in err[0] and f"({what})" in err[0], err
    assert path.is_file() and not path.is_symlink()
    assert len(_set_aside(path)) == 1
    assert _without_seconds(_csv(table)) == _without_seconds(fresh[1])


def test_every_file_records_the_key_it_belongs_to(fresh):
    store = PointCache(fresh[0], __version__)
    for pt in POINTS:
        payload = json.loads(store.path(pt, 0).read_text())
        assert payload["key"] == store.key(pt, 0) and payload["seed"] == 0
        assert payload["version"] == __version__ and payload["row"]["key"] == pt.key


def test_files_of_the_earlier_format_are_not_read(tmp_path, capsys):
    """A file at the name the cache used before it recorded keys is left alone: not read
    (its row is not taken), not warned about, not renamed."""
    text = json.dumps(
        {"point": MF.to_dict(), "seed": 0, "version": __version__},
        sort_keys=True,
        separators=(",", ":"),
    )
    old = tmp_path / f"{hashlib.sha256(text.encode()).hexdigest()[:24]}.json"
    old.write_text(json.dumps({"point": MF.to_dict(), "seed": 0, "row": {"flow": 999.0}}))
    table = run_sweep([MF], cache_dir=tmp_path, **KW)
    assert table["flow"].tolist() != [999.0] and table.attrs["sweep"]["computed"] == 1
    assert capsys.readouterr().err == "" and old.is_file() and not _set_aside(old)


def test_a_resumed_table_is_byte_identical_to_a_fresh_one(fresh, tmp_path):
    """All cached: the same bytes, compute times included; partly cached or no cache: the
    same bytes but the compute times of the points computed again."""
    cache = tmp_path / "cache"
    shutil.copytree(fresh[0], cache)
    assert _csv(run_sweep(POINTS, cache_dir=cache, **KW)) == fresh[1]
    assert "\"['flow', 'headway']\"" in fresh[1]
    store = PointCache(cache, __version__)
    store.path(SIMULATE, 0).unlink()
    store.path(MF, 0).unlink()
    resumed = run_sweep(POINTS, cache_dir=cache, **KW)
    assert resumed.attrs["sweep"]["computed"] == 2
    assert _without_seconds(_csv(resumed)) == _without_seconds(fresh[1])
    assert _without_seconds(_csv(run_sweep(POINTS, **KW))) == _without_seconds(fresh[1])


def echo_point(point: Point, seed: int) -> dict:
    return {"flow": point.density * sum(point.option("window"))}


def test_every_tuple_option_is_the_same_computed_or_cached(tmp_path):
    pts = grid("echo", 1, 0.5, [0.1, 0.2], window=(1, 2), names=["a", "b"])
    first = run_sweep(pts, func=echo_point, cache_dir=tmp_path, **KW)
    second = run_sweep(pts, func=echo_point, cache_dir=tmp_path, **KW)
    assert second.attrs["sweep"]["cached"] == 2
    assert _csv(first) == _csv(second)
    assert first["window"].tolist() == [[1, 2], [1, 2]] == second["window"].tolist()


def test_a_cache_dir_that_is_a_file_is_a_parameter_error(tmp_path):
    path = tmp_path / "cache"
    path.write_text("not a directory")
    with pytest.raises(ParameterError, match="not a directory"):
        run_sweep(POINTS[:1], cache_dir=path, **KW)
    assert path.read_text() == "not a directory"


# ``nasch sweep``: the same four kinds of damage through the command line.

ARGS = ["sweep", "--kind", "mf,simulate", "--vmax", "2", "--p", "0.5", "--density", "0.2,0.4",
        "--length", "30", "--steps", "20", "--warmup", "10", "--replicas", "1",
        "--serial", "--no-progress"]  # fmt: skip


def _entry(cache: Path, kind: str, density: float) -> Path:
    """The cache file of the point (kind, density), found by what the files record."""
    for path in sorted(cache.glob("*.json")):
        point = json.loads(path.read_text())["point"]
        if point["kind"] == kind and point["density"] == density:
            return path
    raise LookupError((kind, density))


@pytest.fixture(scope="module")
def fresh_cli(tmp_path_factory):
    """A fresh ``nasch sweep``'s output directory."""
    out = tmp_path_factory.mktemp("cli")
    assert main([*ARGS, "--out", str(out / "t.csv")]) == 0
    return out


@pytest.mark.parametrize("fault", ["garbage", "truncated", "json-list", "no-row", "wrong-key"])
@pytest.mark.parametrize("kind", ["mf", "simulate"])
def test_nasch_sweep_recomputes_a_damaged_file(fresh_cli, tmp_path, capsys, fault, kind):
    shutil.copytree(fresh_cli, tmp_path, dirs_exist_ok=True)
    cache = tmp_path / "t.csv.cache"
    path = _entry(cache, kind, 0.4)
    FAULTS[fault](path, _entry(cache, "mf" if kind == "simulate" else "simulate", 0.2))
    capsys.readouterr()
    assert main([*ARGS, "--out", str(tmp_path / "t.csv")]) == 0
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and captured.out == ""
    warning, summary = captured.err.splitlines()
    assert str(path) in warning and "damaged cache file" in warning
    assert "4 points (3 cached, 1 computed)" in summary
    assert len(_set_aside(path)) == 1 and _entry(cache, kind, 0.4) == path
    got, want = ((d / "t.csv").read_text() for d in (tmp_path, fresh_cli))
    assert _without_seconds(got) == _without_seconds(want)


def test_nasch_sweep_cache_dir_that_is_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "c").write_text("x")
    code = main([*ARGS, "--out", str(tmp_path / "t.csv"), "--cache-dir", str(tmp_path / "c")])
    err = capsys.readouterr().err.strip().splitlines()
    # The command line checks its paths before anything runs; the cache checks it too (below).
    assert code == 2 and len(err) == 1 and "must be a directory" in err[0]
    assert str(tmp_path / "c") in err[0] and not (tmp_path / "t.csv").exists()


# Disk faults: a write that fails (a full disk, a read-only filesystem) is one line naming the
# file and its errno, exit code 1; no file is half-written, no temporary file is left, and the
# next run finishes the work. Simulated without root: ``os.fsync``, the last step of every
# atomic write before its rename, fails at its Nth call, with the temporary file on disk.


def fail_fsync(monkeypatch, call: int, code: int) -> None:
    """``os.fsync`` raises ``OSError(code)`` at its ``call``-th call (counted from 1)."""
    real, calls = os.fsync, []

    def fsync(fd: int) -> None:
        calls.append(fd)
        if len(calls) == call:
            raise OSError(code, os.strerror(code))
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)


def _temporaries(directory: Path) -> list[Path]:
    return sorted(directory.rglob("*.tmp"))


@pytest.mark.parametrize(
    ("call", "code", "name", "cached"),
    [(3, errno.ENOSPC, "ENOSPC", 2), (5, errno.EROFS, "EROFS", 4)],
    ids=["full-disk-at-a-cache-file", "read-only-at-the-table"],
)
def test_nasch_sweep_disk_fault_is_one_line_and_the_next_run_finishes(
    fresh_cli, tmp_path, capsys, monkeypatch, call, code, name, cached
):
    """The four cache files are written first (the mf curve, then the two simulations), the
    table last: call 3 fails at the first simulation's file, call 5 at the table."""
    out, cache = tmp_path / "t.csv", tmp_path / "t.csv.cache"
    fail_fsync(monkeypatch, call, code)
    assert main([*ARGS, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    target = str(out) if call == 5 else rf"{re.escape(str(cache))}/[0-9a-f]{{24}}\.json"
    line = rf"nasch sweep: error: cannot write {target}: {re.escape(os.strerror(code))} \({name}\)"
    assert re.fullmatch(line + "\n", err), err
    # Nothing half-written: every file of the cache is a whole entry; no temporary file left.
    assert not _temporaries(tmp_path) and not out.exists()
    assert len(list(cache.glob("*.json"))) == cached
    for path in cache.glob("*.json"):
        assert json.loads(path.read_text())["key"] == path.stem
    monkeypatch.undo()
    assert main([*ARGS, "--out", str(out)]) == 0
    assert f"4 points ({cached} cached, {4 - cached} computed)" in capsys.readouterr().err
    got, want = (out.read_text(), (fresh_cli / "t.csv").read_text())
    assert _without_seconds(got) == _without_seconds(want)


def test_a_failed_write_names_the_cache_file_not_its_temporary(tmp_path, monkeypatch):
    fail_fsync(monkeypatch, 1, errno.ENOSPC)
    with pytest.raises(WriteError) as info:
        run_sweep(POINTS, cache_dir=tmp_path, **KW)
    exc = info.value
    assert isinstance(exc, OSError) and exc.errno == errno.ENOSPC
    assert exc.filename == str(PointCache(tmp_path, __version__).path(POINTS[0], 0))
    assert list(tmp_path.iterdir()) == []


def test_a_symlink_loop_in_the_cache_is_unreadable_not_damaged(fresh, tmp_path, capsys):
    """A loop is a path that cannot be followed: an error naming it, not a damaged file set
    aside (nothing to set aside) and recomputed (its file could not be written either)."""
    cache = tmp_path / "cache"
    shutil.copytree(fresh[0], cache)
    path = PointCache(cache, __version__).path(MF, 0)
    path.unlink()
    path.symlink_to(path.name)
    with pytest.raises(ReadError) as info:
        run_sweep(POINTS, cache_dir=cache, **KW)
    assert info.value.errno == errno.ELOOP and info.value.filename == str(path)
    assert "damaged" not in capsys.readouterr().err
    assert path.is_symlink() and not _set_aside(path)
    # The command line: one line, exit code 1.
    shutil.copytree(cache, tmp_path / "t.csv.cache", symlinks=True)
    link = tmp_path / "t.csv.cache" / path.name
    argv = ["sweep", "--kind", "mf", "--vmax", "1", "--p", "0.5", "--density", "0.4"]
    assert main([*argv, "--serial", "--no-progress", "--out", str(tmp_path / "t.csv")]) == 1
    err = capsys.readouterr().err
    assert err == f"nasch sweep: error: cannot read {link}: {os.strerror(errno.ELOOP)} (ELOOP)\n"


@pytest.mark.parametrize("target", ["missing", "loop"])
def test_a_cache_dir_that_is_a_broken_symlink_is_a_parameter_error(tmp_path, target):
    link = tmp_path / "cache"
    link.symlink_to(tmp_path / "missing" if target == "missing" else link)
    with pytest.raises(ParameterError, match="symlink"):
        run_sweep(POINTS[:1], cache_dir=link, **KW)
    assert link.is_symlink() and not (tmp_path / "missing").exists()


def _dead_pid() -> int:
    """The pid of a process that has ended (and been reaped)."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_stale_temporary_files_are_removed_and_live_ones_kept(tmp_path):
    """A run killed outright leaves its temporary files: the next run removes those of a
    writer that has ended and any older than STALE_SECONDS (a write takes milliseconds: an
    old file of a live pid is a reused pid's); those of a live run (another run into the same
    cache) and every other file stay."""
    host = _writer().split("-")[1]
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        name = f"{'a' * 24}.json"
        old = time.time() - STALE_SECONDS - 60
        stale = {
            f".{name}.{_dead_pid()}-{host}.abcdefgh.tmp": None,  # this host, writer gone
            f".{name}.{live.pid}-{host}.mnopqrst.tmp": old,  # old: its pid has been reused
            f".{name}.{live.pid}-00000000.ijklmnop.tmp": old,  # another host's, old
            f".{name}.qrstuvwx.tmp": old,  # an earlier version's, old
        }
        kept = {
            f".{name}.{live.pid}-{host}.abcdefgh.tmp": None,  # a live writer's (another run)
            f".{name}.{os.getpid()}-{host}.ijklmnop.tmp": None,  # this process's
            f".{name}.{_dead_pid()}-00000000.qrstuvwx.tmp": None,  # another host's, recent
            f".{name}.abcdefgh.tmp": None,  # an earlier version's, recent
            f".t.csv.{_dead_pid()}-{host}.abcdefgh.tmp": None,  # not a cache file's
            ".notes.tmp": old,  # not ours at all
        }
        for file, mtime in {**stale, **kept}.items():
            (tmp_path / file).write_text('{"half": ')
            if mtime is not None:
                os.utime(tmp_path / file, (mtime, mtime))
        table = run_sweep(POINTS[:1], cache_dir=tmp_path, **KW)
    finally:
        live.kill()
        live.wait()
    assert table.attrs["sweep"]["computed"] == 1
    left = {p.name for p in tmp_path.glob(".*.tmp")}
    assert left == set(kept)


def test_a_temporary_name_records_its_writer(tmp_path, monkeypatch):
    seen = []
    real = os.replace

    def replace(src, dst):
        seen.append(Path(src).name)
        real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    run_sweep(POINTS[:1], cache_dir=tmp_path, **KW)
    assert re.fullmatch(rf"\.[0-9a-f]{{24}}\.json\.{_writer()}\.[a-z0-9_]{{8}}\.tmp", seen[0])
