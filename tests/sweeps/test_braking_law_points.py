"""Points with a braking law: the law reaches the computation and is part of the key; a
constant law keeps today's keys, tables and caches."""

from __future__ import annotations

import pytest

from nasch.cli import main
from nasch.lifetime import free_flow_lifetime
from nasch.params import ParameterError
from nasch.simulate import simulate
from nasch.sweeps import Point, evaluate_point, law_label, run_sweep

OPTS = {"length": 60, "steps": 300, "warmup": 100, "replicas": 2, "observables": ("flow",)}
#: The key of this NaSch point, recorded before points could carry a law.
NASCH_KEY = "812ca34ead91611c"
VDR = (0.5, 0.1, 0.1)


def test_a_constant_law_keeps_the_nasch_key():
    assert Point("simulate", 1, 0.5, 0.3, OPTS).key == NASCH_KEY
    assert Point("simulate", 1, 0.5, 0.3, {**OPTS, "braking": [0.5, 0.5]}).key == NASCH_KEY
    assert Point("simulate", 1, 0.5, 0.3, {**OPTS, "braking": [0.5, 0.5]}).options == (
        Point("simulate", 1, 0.5, 0.3, OPTS).options
    )


def test_different_laws_have_different_keys():
    keys = {
        Point("simulate", 2, 0.1, 0.3, {**OPTS, "braking": law}).key
        for law in [(0.1, 0.1, 0.1), (0.5, 0.1, 0.1), (0.6, 0.1, 0.1), (0.1, 0.1, 0.0)]
    }
    assert len(keys) == 4


def test_the_law_reaches_the_simulation():
    pt = Point("simulate", 2, 0.1, 0.3, {**OPTS, "braking": VDR})
    assert pt.law == VDR
    row = evaluate_point(pt, 77)
    want = simulate(2, list(VDR), density=0.3, seed=77, **{**OPTS, "observables": ["flow"]})
    assert row["flow"] == want.flow.value
    assert row["flow"] != evaluate_point(Point("simulate", 2, 0.1, 0.3, OPTS), 77)["flow"]


def test_lifetime_points_run_the_lifetime_with_the_law():
    opts = {"length": 200, "steps": 2000, "replicas": 3}
    row = evaluate_point(Point("lifetime", 5, 0.01, 0.25, {**opts, "braking": [0.5] + [0.01] * 5}),
                         5)  # fmt: skip
    want = free_flow_lifetime(5, [0.5] + [0.01] * 5, density=0.25, seed=5, **opts)
    assert row["lifetime"] == want.mean.value and row["lifetime_steps"] == 2000
    assert row["lifetime_censored"] == want.censored_fraction


def test_bad_laws_in_points_are_named():
    with pytest.raises(ParameterError, match=r"contradicts p=0\.5"):
        Point("simulate", 1, 0.5, 0.3, {"braking": [0.2, 0.2]})
    with pytest.raises(ParameterError, match="must be one of the law's values"):
        Point("simulate", 2, 0.3, 0.3, {"braking": VDR})
    with pytest.raises(ParameterError, match="vmax \\+ 1 = 3"):
        Point("simulate", 2, 0.1, 0.3, {"braking": [0.5, 0.1]})


def test_law_label():
    assert law_label([0.5, 0.01, 0.01, 0.01]) == 0.01
    assert law_label([0.3, 0.3, 0.0]) == 0.3
    assert law_label([0.2, 0.4]) == 0.4  # a tie goes to the higher velocity


def test_cached_law_points_read_back_and_nasch_sweep_takes_a_law(tmp_path):
    pts = [Point("simulate", 2, 0.1, c, {**OPTS, "braking": VDR}) for c in (0.2, 0.3)]
    first = run_sweep(pts, client="serial", cache_dir=tmp_path / "c", progress=False)
    again = run_sweep(pts, client="serial", cache_dir=tmp_path / "c", progress=False)
    assert again.attrs["sweep"]["cached"] == 2
    assert first["flow"].tolist() == again["flow"].tolist()
    out = tmp_path / "t.csv"
    argv = ["sweep", "--kind", "simulate", "--serial", "--no-progress", "--vmax", "2", "--p",
            "0.1", "--p0", "0.5", "--density", "0.2", "--length", "60", "--steps", "300",
            "--warmup", "100", "--replicas", "2", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    header, row = out.read_text().splitlines()[:2]
    assert header.startswith("kind,vmax,p,density,braking,")
    assert row.startswith('simulate,2,0.1,0.2,"[0.5, 0.1, 0.1]",')
