"""pMF without every state that cannot recur (``goe="n-step"``): the excluded pairs, the
restricted measure, vmax=1 unchanged, and vmax=2 against the simulation."""

import numpy as np
import pytest

from nasch import ParameterError
from nasch.goe import forbidden_pairs, recurrent_pairs
from nasch.simulate import simulate
from nasch.theory import exact_vmax1, paradisical_mean_field
from nasch.theory._paradisical import _cold_guess, _limit
from nasch.theory._paradisical_pairs import excluded_pairs, pairs_pmf, two_step_pairs

DENS = [0.1, 0.2, 0.35, 0.5, 0.7, 0.9]


@pytest.mark.parametrize("vmax", [1, 2, 3])
def test_two_step_closed_form_is_the_iterated_search(vmax):
    closed, search = two_step_pairs(vmax), forbidden_pairs(vmax, steps=2)
    width = closed.shape[1]
    assert (search[:, :width] == closed).all() and not search[:, width:].any()


def test_n_step_pairs_for_vmax2_are_the_two_step_ones():
    bad = excluded_pairs(2, "n-step")
    assert (bad == two_step_pairs(2)).all()
    assert bad[0, 2, 2] and not bad[1, 2, 2] and not bad[2, 2, 2]
    # vmax = 3: a third update excludes 0.....3, a fourth nothing more.
    bad3, steps = recurrent_pairs(3)
    assert steps == 4
    extra = bad3 & ~np.pad(two_step_pairs(3), ((0, 0), (0, 1), (0, 0)))
    assert [tuple(int(i) for i in x) for x in zip(*np.nonzero(extra), strict=True)] == [(0, 5, 3)]


def test_one_step_is_the_default_bit_for_bit():
    a = paradisical_mean_field(2, 0.5, DENS)
    b = paradisical_mean_field(2, 0.5, DENS, goe="one-step")
    assert [r.flow for r in a] == [r.flow for r in b]
    assert all((x.g == y.g).all() for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("vmax", [1, 2, 3])
@pytest.mark.parametrize("p", [0.1, 0.5, 0.9])
def test_pair_measure_on_the_one_step_set_is_one_step_pmf(vmax, p):
    # The general transfer matrix over (last velocity, empty cells) reduces to pMF's own.
    old = paradisical_mean_field(vmax, p, DENS)

    def limit(c):
        return _limit(vmax, p, c, "R1234")

    new = pairs_pmf(vmax, p, DENS, "R1234", "one-step", limit=limit, cold_guess=_cold_guess)
    for x, y in zip(old, new, strict=True):
        assert abs(x.flow - y.flow) < 1e-11
        assert np.max(np.abs(x.g - y.g)) < 1e-10
        # The geometric tails may be cut one term apart (at 1e-16); compare the head.
        assert np.max(np.abs(x.headway_distribution[:5] - y.headway_distribution[:5])) < 1e-10
        assert np.max(np.abs(x.jam_sizes[:5] - y.jam_sizes[:5])) < 1e-10


@pytest.mark.parametrize("p", [0.1, 0.5, 0.9])
def test_vmax1_unchanged_and_exact(p):
    one = paradisical_mean_field(1, p, DENS)
    many = paradisical_mean_field(1, p, DENS, goe="n-step")
    for a, b, c in zip(one, many, DENS, strict=True):
        assert abs(a.flow - b.flow) < 1e-11
        assert abs(b.flow - exact_vmax1(1, p, c).flow) < 1e-11


@pytest.mark.parametrize("c", [0.15, 0.5, 0.8])
def test_measure_normalised_with_the_density_and_no_excluded_pair(c):
    r = paradisical_mean_field(2, 0.5, c, goe="n-step")
    assert abs(r.extra["c_v"].sum() - c) < 1e-12
    occ = r.cluster3_occupation
    assert abs(sum(occ.values()) - 1.0) < 1e-12
    assert abs(sum(v for k, v in occ.items() if k[1] == "1") - c) < 1e-12
    assert abs(r.jam_sizes.sum() - 1.0) < 1e-12
    # State (a, s) is a * (D + 1) + s with D = 3: a car of velocity 2 may not follow two
    # empty cells behind a stopped car, but may behind a moving one.
    m = r.extra["transfer_matrix"]
    assert m[0 * 4 + 2, 2 * 4] == 0.0 and m[1 * 4 + 2, 2 * 4] > 0.0
    assert m[0 * 4 + 3, 2 * 4] > 0.0
    # One-step pMF's headway law does not depend on the car's velocity; here it does.
    assert r.residual < 1e-10


def test_vmax2_n_step_is_closer_to_the_simulation():
    # p = 1/2, c = 0.5 (seed 7, L = 1000, 2 x 8000 steps): one-step pMF is 6.3e-3 below the
    # simulation, n-step 4.4e-3; the difference is ~10 standard errors.
    sim = simulate(2, 0.5, density=0.5, length=1000, warmup=2000, steps=8000, replicas=2,
                   seed=7, observables=["flow"]).flow  # fmt: skip
    one = paradisical_mean_field(2, 0.5, 0.5).flow
    many = paradisical_mean_field(2, 0.5, 0.5, goe="n-step").flow
    assert abs(many - sim.value) + 5 * sim.stderr < abs(one - sim.value)
    assert many > one  # the extra exclusion raises the flow, towards the data


def test_goe_validation_names_the_option():
    with pytest.raises(ParameterError, match="goe"):
        paradisical_mean_field(2, 0.5, 0.3, goe="two-step")
    with pytest.raises(ParameterError, match="goe"):
        paradisical_mean_field(2, 0.5, 0.3, goe=2)
    with pytest.raises(ParameterError, match="goe='n-step'"):
        paradisical_mean_field(4, 0.5, 0.3, goe="n-step")


def test_n_step_refuses_a_velocity_dependent_law():
    # The pair tables of the n-step set are NaSch's: a law must not be solved silently.
    from nasch.params import ParameterError
    from nasch.theory import paradisical_mean_field

    with pytest.raises(ParameterError, match="goe='n-step' is implemented for a constant p"):
        paradisical_mean_field(2, [0.5, 0.1, 0.1], 0.3, goe="n-step")
    one = paradisical_mean_field(2, [0.5, 0.1, 0.1], 0.3)
    assert 0 < one.flow <= 2 * 0.3  # at most vmax c
