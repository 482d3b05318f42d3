"""Paradisical mean field: the Garden-of-Eden set by brute force, vmax=1 exact, the measure."""

import itertools

import numpy as np
import pytest

from nasch import ParameterError, has_predecessor
from nasch.lattice import format_configuration
from nasch.theory import exact_vmax1, mean_field, paradisical_mean_field
from nasch.theory._paradisical import goe_patterns


def _images(length, vmax):
    """Every configuration string one parallel update (both R3 outcomes) can produce."""
    out = set()
    for n in range(length + 1):
        for pos in itertools.combinations(range(length), n):
            for vel in itertools.product(range(vmax + 1), repeat=n):
                v_new = []
                for i in range(n):
                    gap = (pos[(i + 1) % n] - pos[i] - 1) % length if n > 1 else length - 1
                    v_new.append(min(vel[i] + 1, vmax, gap))
                for brakes in itertools.product((0, 1), repeat=n):
                    v = [max(a - 1, 0) if b else a for a, b in zip(v_new, brakes, strict=True)]
                    moved = sorted(((pos[i] + v[i]) % length, v[i]) for i in range(n))
                    out.add(
                        format_configuration(
                            np.array([x for x, _ in moved]), np.array([u for _, u in moved]), length
                        )
                    )
    return out


def _contains_pattern(text, patterns):
    doubled = text + text  # cyclic windows of a ring
    return any(
        all(
            (a == "." and b == ".") or (a != "." and b == a)
            for a, b in zip(pat, doubled[i:], strict=False)
        )
        for pat in patterns
        for i in range(len(text))
        if len(pat) <= len(text)
    )


@pytest.mark.parametrize(("vmax", "max_length"), [(1, 6), (2, 5), (3, 4)])
def test_goe_patterns_are_exactly_the_unreachable_rings(vmax, max_length):
    patterns = goe_patterns(vmax)
    for length in range(vmax + 2, max_length + 1):
        images = _images(length, vmax)
        for n in range(length + 1):
            for pos in itertools.combinations(range(length), n):
                for vel in itertools.product(range(vmax + 1), repeat=n):
                    text = format_configuration(np.array(pos, int), np.array(vel, int), length)
                    reachable = text in images
                    assert reachable == (not _contains_pattern(text, patterns)), text
                    assert reachable == has_predecessor(text, vmax=vmax)


def test_goe_patterns_as_windows_agree_with_has_predecessor():
    assert goe_patterns(1) == ["01", "11"]
    assert {"02", "0.2", "12", "1.2"} <= set(goe_patterns(2))  # Fig. 5: "x2" and "x.2"
    for pat in goe_patterns(3):
        assert not has_predecessor(pat, vmax=3, ring=False)
        assert has_predecessor(pat[1:], vmax=3, ring=False)  # minimal


@pytest.mark.parametrize(
    ("p", "c"), [(p, c) for p in (0.1, 0.5, 0.9) for c in (0.05, 0.3, 0.6, 0.9)]
)
def test_vmax1_is_exact_eq_goec1(p, c):
    r = paradisical_mean_field(1, p, c)
    q, d = 1 - p, 1 - c
    c1 = 0.5 * (1 - np.sqrt(1 - 4 * q * d * c))  # Eq. (GoEc1)
    # The solve's error is |J^+| times its residual (Newton may stop anywhere below the
    # polish goal 1e-12, or up to tol): |J^+|_inf <= 43 at these solutions (p = 0.1,
    # c = 0.9), measured; plus the closed forms' round-off, a few u.
    solved = 50.0 * r.residual + 1e-14
    assert abs(r.flow - c1) < solved and abs(r.flow - exact_vmax1(1, p, c).flow) < solved
    c0 = c - c1
    norm = 1 / (c0 + d)
    assert abs(r.extra["c_v"][0] - c0) < solved
    assert abs(norm * q * c * d - c1) < 1e-12  # Eq. (pmf11) holds at the solution
    assert abs(norm * (c0 + p * d) * c - c0) < 1e-12  # Eq. (pmf10)
    assert r.residual <= 1e-10


@pytest.mark.parametrize("vmax", [2, 3])
@pytest.mark.parametrize(("p", "c"), [(0.25, 0.2), (0.5, 0.5), (0.75, 0.8)])
def test_measure_against_direct_transfer_matrix_products(vmax, p, c):
    r = paradisical_mean_field(vmax, p, c)
    assert r.residual <= 1e-10
    x = r.extra["weights"]
    m = r.extra["transfer_matrix"]
    empty = np.zeros_like(m)
    for s in range(vmax + 1):
        empty[s, min(s + 1, vmax)] = 1.0
    car = [np.zeros_like(m) for _ in range(vmax + 1)]
    for s in range(vmax + 1):
        for v in range(s + 1):
            car[v][s, 0] = x[v]
    assert np.allclose(empty + sum(car), m, atol=0, rtol=1e-14)
    w, vr = np.linalg.eig(m)
    k = np.argmax(w.real)
    lam, right = w[k].real, np.abs(vr[:, k].real)
    w, vl = np.linalg.eig(m.T)
    left = np.abs(vl[:, np.argmax(w.real)].real)
    z = left @ right
    cv = np.array([left @ car[v] @ right / (lam * z) for v in range(vmax + 1)])
    assert np.max(np.abs(cv - r.extra["c_v"])) < 1e-10
    assert abs(cv.sum() - c) < 1e-10
    gaps = [
        (np.linalg.matrix_power(empty, k) @ sum(car) @ right)[0] / (lam ** (k + 1) * right[0])
        for k in range(3 * vmax)
    ]
    assert np.max(np.abs(np.array(gaps) - r.headway_distribution[: 3 * vmax])) < 1e-10
    # One MF step with this headway law reproduces the velocity densities.
    kern = np.zeros(vmax + 1)
    for v in range(vmax + 1):
        u = min(v + 1, vmax)
        for k in range(u):
            v2, prob = k, gaps[k]
            kern[v2] += cv[v] * prob * ((1 - p) if v2 else 1.0)
            if v2:
                kern[v2 - 1] += cv[v] * prob * p
        tail = 1 - sum(gaps[:u])
        kern[u] += cv[v] * tail * (1 - p)
        kern[u - 1] += cv[v] * tail * p
    assert np.max(np.abs(kern - r.extra["c_v"])) < 1e-10
    assert abs(sum(r.cluster3_occupation.values()) - 1) < 1e-12
    assert (
        abs(
            r.cluster3_occupation["010"]
            + r.cluster3_occupation["011"]
            + r.cluster3_occupation["110"]
            + r.cluster3_occupation["111"]
            - c
        )
        < 1e-12
    )


@pytest.mark.parametrize("p", [0.01, 0.25, 0.5, 0.75, 0.99])
def test_vmax2_fundamental_diagram_improves_on_mf(p):
    dens = np.linspace(0.02, 0.98, 50)
    res = paradisical_mean_field(2, p, dens)
    mf = mean_field(2, p, dens)
    assert max(r.residual for r in res) <= 1e-10
    assert all(a.flow >= b.flow - 1e-12 for a, b in zip(res, mf, strict=True))


def test_edges_and_errors():
    assert paradisical_mean_field(2, 0.5, 0.0).flow == 0.0
    assert paradisical_mean_field(2, 0.5, 1.0).flow == 0.0
    r = paradisical_mean_field(2, 0.5, 0.3, ordering="R2341")
    assert r.velocity_distribution[0] == 0.0
    for p in (0.0, 1.0):
        with pytest.raises(ParameterError, match=r"p must be in \(0, 1\)"):
            paradisical_mean_field(2, p, 0.3)
