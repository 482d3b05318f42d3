"""The report's point kinds are sweep kinds: the correlation-length groups, the deterministic
limits; the report's point function is the sweeps' own."""

from __future__ import annotations

import numpy as np
import pytest

from nasch.observables import correlation_length
from nasch.observables.envelope import envelope_correlation_length
from nasch.params import ParameterError
from nasch.report import report_point
from nasch.simulate import simulate
from nasch.sweeps import XI_ENV, XI_KIND, Point, evaluate_point, safe_evaluate
from nasch.sweeps._kinds import known_kinds

XI_OPTS = dict(length=200, groups=3, replicas=2, steps=400, warmup=200, correlation_range=12)


def test_a_correlation_length_point_is_its_groups_of_simulations():
    point = Point(XI_KIND, 2, 0.1, 1 / 3, XI_OPTS)
    row = evaluate_point(point, 11)
    # Recomputed here from the definition: the groups' seeds spawned from the point's seed,
    # the package's fit and the envelope of the peaks over the groups' C(r).
    opts = {k: v for k, v in XI_OPTS.items() if k != "groups"}
    runs = [
        simulate(2, 0.1, density=1 / 3, seed=child, observables=["flow", "correlation"], **opts)
        for child in np.random.SeedSequence(11).spawn(3)
    ]
    corr = np.array([r.correlation.value for r in runs], dtype=float)
    env, last = envelope_correlation_length(corr, 3)
    fit = correlation_length(corr)
    assert row["flow"] == pytest.approx(np.mean([r.flow.value for r in runs]), rel=1e-15)
    assert row["correlation_length"] == fit.value and row[XI_ENV] == env.value
    assert row[f"{XI_ENV}_stderr"] == env.stderr and row[f"{XI_ENV}_r"] == last
    assert evaluate_point(point, 11) == row  # the seed fixes it


@pytest.mark.parametrize(
    ("vmax", "p", "density", "flow"),
    [(2, 0.0, 0.2, 0.4), (2, 0.0, 0.5, 0.5), (5, 0.0, 1 / 6, 5 / 6)],
)
def test_a_deterministic_point_is_the_p0_limit(vmax, p, density, flow):
    # p = 0: J = min(c vmax, 1 - c) (the paper's Sec. 5.1).
    assert evaluate_point(Point("deterministic", vmax, p, density), 0)["flow"] == pytest.approx(
        flow, abs=1e-15
    )


def test_a_deterministic_point_elsewhere_is_an_error_row():
    row = safe_evaluate(Point("deterministic", 2, 0.5, 0.3), 0)
    assert row == {"error": "ParameterError: deterministic needs p = 0 or 1, got 0.5"}
    assert evaluate_point(Point("deterministic", 2, 1.0, 0.3), 0)["flow"] >= 0.0


def test_the_kinds_are_registered_with_their_options():
    assert {XI_KIND, "deterministic"} <= set(known_kinds())
    with pytest.raises(ParameterError, match=r"xi_envelope point option .* \['observables'\]"):
        Point(XI_KIND, 2, 0.1, 1 / 3, {**XI_OPTS, "observables": ["flow"]})
    with pytest.raises(ParameterError, match=r"^deterministic point option: the kind takes none"):
        Point("deterministic", 2, 0.0, 0.3, {"length": 10})
    assert report_point is safe_evaluate
