"""Damaged cache files are moved aside and recomputed; a resumed table equals a fresh one.

Every fault (garbage bytes, a truncated or empty file, valid JSON of the wrong shape, the
file of another point copied over this one's) goes through :func:`run_sweep` and through
``nasch sweep``: one warning line names the file, the file is renamed ``NAME.bad-<time>``,
the point is computed again and the table is the fresh run's. The points are mean-field
theory at vmax=1 (a closed form: bit-identical whether solved alone or along a curve) and
one tiny simulation with a tuple option (``observables``).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import shutil
from pathlib import Path

import pytest

from nasch import __version__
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


def test_an_unreadable_entry_is_set_aside(fresh, tmp_path, capsys):
    """A directory where a point's file should be cannot be read as one: moved aside too."""
    cache = tmp_path / "cache"
    shutil.copytree(fresh[0], cache)
    path = PointCache(cache, __version__).path(MF, 0)
    path.unlink()
    path.mkdir()
    table = run_sweep(POINTS, cache_dir=cache, **KW)
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and str(path) in err[0] and "IsADirectoryError" in err[0]
    assert path.is_file() and _set_aside(path)[0].is_dir()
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
