"""Smoke test of ``nasch reproduce --tiny`` through the command line, and its failure modes."""

from __future__ import annotations

import re
import socket
import time
from html import escape
from html.parser import HTMLParser
from pathlib import Path

import pandas as pd
import pytest

from nasch.cli import main
from nasch.report import CLAIMS, FIGURES, report_point, sweep_plan
from nasch.sweeps import run_sweep


class _Links(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("href", "src") and value:
                self.links.append(value)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    (out / "my-notes.txt").write_text("keep me")
    (out / "figures").mkdir()
    (out / "figures" / "mine.png").write_bytes(b"not ours")
    start = time.monotonic()
    code = main(["reproduce", "--out", str(out), "--tiny", "--serial", "--no-progress"])
    seconds = time.monotonic() - start
    assert code == 0
    return out, seconds


def test_every_figure_file_and_claim_row_exists(report):
    out, seconds = report
    html = (out / "index.html").read_text()
    for job in FIGURES:
        files = [out / "figures" / f"{job.stem}.{ext}" for ext in ("png", "svg", "csv")]
        if all(f.exists() for f in files):
            assert f"figures/{job.stem}.png" in html
            assert files[0].read_bytes()[:4] == b"\x89PNG" and files[0].stat().st_size > 1000
            assert pd.read_csv(files[2]).shape[0] > 0
        else:  # allowed only when the report says why
            assert re.search(rf"id='{job.stem}'>.*?not available: ", html, re.S), job.stem
    claims = pd.read_csv(out / "claims.csv")
    assert len(claims) == len(CLAIMS)
    assert set(claims["verdict"].map(lambda v: v.split(":")[0])) <= {
        "holds", "does not hold", "partly", "not available"
    }  # fmt: skip
    for claim in claims["claim"]:
        assert escape(claim) in html
    assert "tiny" in html and "smoke-test size" in html
    print(f"tiny reproduce: {seconds:.1f} s")


def test_index_references_only_existing_files(report):
    out, _ = report
    parser = _Links()
    parser.feed((out / "index.html").read_text())
    assert len(parser.links) > 3 * len(FIGURES) // 2
    for link in parser.links:
        assert (out / link).is_file(), link


def test_existing_directory_is_reused_and_nothing_half_written(report):
    out, _ = report
    assert (out / "my-notes.txt").read_text() == "keep me"
    assert (out / "figures" / "mine.png").read_bytes() == b"not ours"
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]


def test_second_run_recomputes_nothing(report):
    """Every sweep of the report again on the report's cache: nothing is computed but the
    points that failed (error rows are never cached)."""
    out, _ = report
    files = len(list((out / "cache").glob("*.json")))
    failed = pd.read_csv(out / "sweeps.csv").set_index("name")["failed"].astype(str)
    for spec in sweep_plan("tiny"):
        table = run_sweep(
            spec.points, func=report_point, client="serial", cache_dir=out / "cache", progress=False
        )
        errors = int(table["error"].notna().sum()) if "error" in table else 0
        assert table.attrs["sweep"]["computed"] == errors, spec.name
        assert failed[spec.name].startswith(str(errors)), spec.name
    assert len(list((out / "cache").glob("*.json"))) == files


def test_unreachable_scheduler_is_a_clear_error_and_writes_nothing(tmp_path, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "never"
    start = time.monotonic()
    code = main(
        ["reproduce", "--out", str(out), "--tiny", "--scheduler", f"tcp://127.0.0.1:{port}"]
    )
    assert code == 2 and time.monotonic() - start < 10
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not reachable" in err[0] and str(port) in err[0]
    assert not out.exists()


def test_sweep_command_writes_csv_and_parquet(tmp_path, capsys):
    out = tmp_path / "mf.csv"
    args = ["sweep", "--kind", "mf", "--vmax", "1,2", "--p", "0.5", "--density", "0.1:0.3:0.1"]
    assert main([*args, "--out", str(out), "--serial", "--no-progress"]) == 0
    table = pd.read_csv(out)
    assert len(table) == 6 and {"flow", "seed", "version", "vmax"} <= set(table.columns)
    pq = tmp_path / "mf.parquet"
    assert main([*args, "--out", str(pq), "--serial", "--no-progress"]) == 0
    assert pd.read_parquet(pq)["flow"].tolist() == table["flow"].tolist()
    assert "6 points" in capsys.readouterr().err
    # Several kinds: each gets only its own options (n for cluster, ring size for simulate).
    both = tmp_path / "both.csv"
    more = ["--kind", "cluster,mf", "--n", "2", "--length", "50", "--out", str(both)]
    assert main(["sweep", *args[3:], *more, "--serial", "--no-progress"]) == 0
    table = pd.read_csv(both)
    assert sorted(set(table["kind"])) == ["cluster", "mf"] and len(table) == 12
    assert (table.loc[table["kind"] == "cluster", "n"] == 2).all()
    assert table.loc[table["kind"] == "mf", "n"].isna().all() and "length" not in table
    assert main([*args, "--out", str(tmp_path / "x.txt"), "--serial"]) == 2
    assert not Path(tmp_path / "x.txt").exists()


@pytest.mark.slow
def test_tiny_report_on_a_local_cluster_equals_the_serial_one(report, tmp_path):
    """The whole tiny report on a 2-worker LocalCluster: every sweep table equals the serial
    run's (compute times aside), so the verdicts are the same too."""
    serial, _ = report
    out = tmp_path / "dask"
    assert main(["reproduce", "--out", str(out), "--tiny", "--workers", "2", "--no-progress"]) == 0
    for path in sorted((serial / "tables").glob("*.csv")):
        a = pd.read_csv(path).drop(columns=["seconds"])
        b = pd.read_csv(out / "tables" / path.name).drop(columns=["seconds"])
        pd.testing.assert_frame_equal(a, b, check_exact=True)
    claims = [pd.read_csv(d / "claims.csv")["verdict"] for d in (serial, out)]
    pd.testing.assert_series_equal(*claims)
