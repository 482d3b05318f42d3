"""Every size limit fails fast through the CLI: exit 2, one line naming the size and the
limit, no traceback; and the vmax = 1 closed form works for a ring of 10^10 cells."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import pytest

from nasch._limits import MAX_DENSITIES, machine_memory, max_workers
from nasch.cli import main
from nasch.exact.ring_vmax1 import _headway_float, _p_zero_log, flow_infinite

LIMITS = [
    # (arguments, words the one line must contain)
    (
        ["theory", "comf", "--vmax", "1000", "--p", "0.5", "--density", "0.3"],
        ["vmax=1000", "memory"],
    ),
    (
        ["theory", "cluster", "--vmax", "2", "--p", "0.5", "--density", "0.3", "--n", str(10**11)],
        ["n=100000000000", "limit of 10000000"],
    ),
    (["theory", "mf", "--vmax", "100000", "--p", "0.5", "--density", "0.3"], ["vmax", "2000"]),
    (["theory", "pmf", "--vmax", "100000", "--p", "0.5", "--density", "0.3"], ["vmax", "100"]),
    (["theory", "comf", "--vmax", "100000", "--p", "0.5", "--density", "0.3"], ["vmax=100000"]),
    (
        ["simulate", "--vmax", "1", "--p", "0.5", "--length", "100", "--density", "0.5",
         "--replicas", "1000000000"],
        ["replicas=1000000000", "memory"],
    ),
    (
        ["spacetime", "--vmax", "1", "--p", "0.5", "--length", "1000000000", "--density", "0.5",
         "--steps", "1000000"],
        ["steps=1000000", "length=1000000000", "memory"],
    ),
    (
        ["theory", "mf", "--vmax", "1", "--p", "0.5", "--density", "0:1:1e-9"],
        ["density", "1000000000", str(MAX_DENSITIES)],
    ),
    (
        ["exact", "--vmax", "1", "--p", "1/2", "--length", str(10**7), "--cars", "3",
         "--closed-form", "--fraction"],
        ["headways", "100000"],
    ),
    # 10^11 distances (800 GB): a MemoryError traceback without the check, at any memory.
    (
        ["theory", "exact", "--vmax", "1", "--p", "0.25", "--density", "0.3",
         "--correlation-range", str(10**11)],
        ["correlation-range=100000000000", "memory"],
    ),
]  # fmt: skip

#: Sizes that fit a real machine but not one of 1 MiB (machine_memory patched): each used
#: to run unchecked, so without its check the command succeeds and the test fails, cheaply.
MEMORY_LIMITS = [
    (
        ["theory", "exact", "--vmax", "1", "--p", "0.25", "--density", "0.3",
         "--correlation-range", "100000"],
        ["correlation-range=100000 with --density of 1 value", "6.1 MiB"],
    ),
    (
        ["exact", "--vmax", "2", "--p", "0.5", "--length", "14", "--cars", "7"],
        ["exact enumeration of vmax=2, length=14, cars=7", "8737 states"],
    ),
    (
        ["exact", "--vmax", "100000", "--p", "0.5", "--p0", "0.6", "--length", "10", "--cars",
         "3"],
        ["--p0 with vmax=100000", "vmax + 1 entries"],
    ),
    (
        ["exact", "--boundary", "open", "--alpha", "0.3", "--beta", "0.7", "--vmax", "2", "--p",
         "0.25", "--length", "8"],
        ["open road of vmax=2, length=8", "1933 states"],
    ),
    (
        ["exact", "--boundary", "open", "--alpha", "0.3", "--beta", "0.7", "--vmax", "1", "--p",
         "0.25", "--length", "12"],
        ["open road of vmax=1, length=12", "2^12 states"],
    ),
]  # fmt: skip


def _one_line_error(capsys, argv, words):
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    assert captured.out == ""
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


@pytest.mark.parametrize("argv, words", LIMITS, ids=[" ".join(a[:2]) for a, _ in LIMITS])
def test_size_limit(capsys, argv, words):
    line = _one_line_error(capsys, argv, words)
    if "memory" in words:
        assert "this machine" in line


@pytest.mark.parametrize("argv, words", MEMORY_LIMITS, ids=[" ".join(a[:2]) for a, _ in
                                                             MEMORY_LIMITS])  # fmt: skip
def test_memory_limit_on_a_small_machine(capsys, monkeypatch, argv, words):
    monkeypatch.setattr("nasch._limits.machine_memory", lambda: 2**20)
    line = _one_line_error(capsys, argv, [*words, "memory", "1 MiB of this machine"])
    assert line.startswith(f"nasch {argv[0]}: error: ")


def test_open_road_is_refused_before_its_search(capsys, monkeypatch):
    """``--length 40 --max-states 10^8`` searched for 90 s (1.3 GB) without a word; the bound
    on its states is known at once."""

    def never(*args, **kwargs):
        raise AssertionError("the search started before its size was checked")

    monkeypatch.setattr("nasch.exact.open_road._cells_chain", never)
    argv = ["exact", "--boundary", "open", "--alpha", ".3", "--beta", ".7", "--vmax", "5",
            "--p", ".25", "--length", "40"]  # fmt: skip
    for extra in ([], ["--max-states", "100000000"]):
        _one_line_error(capsys, [*argv, *extra], ["more than 10^15 states", "max_states="])


def test_exact_ring_at_any_vmax(capsys):
    """The flow of 3 cars in 10 cells is that of vmax = 7 for every larger vmax: 16384 used to
    raise, 65535 to print 0.0, 10^9 to take 15.7 GB (16384 first: the test stops there)."""
    argv = ["exact", "--p", "0.5", "--length", "10", "--cars", "3", "--json"]
    assert main([*argv, "--vmax", "7"]) == 0
    ref = json.loads(capsys.readouterr().out)
    for vmax in (16384, 10**9):
        assert main([*argv, "--vmax", str(vmax)]) == 0
        data = json.loads(capsys.readouterr().out)
        assert data["vmax"] == vmax and abs(data["flow"] - ref["flow"]) < 1e-14
        assert len(data["g"]) == (vmax + 1 if vmax <= 2**16 else 9)


def test_lifetime_limits():
    """free_flow_lifetime checks what simulate checks, before the engine: no car (a
    SystemError from the kernel), replicas beyond the memory (grew without bound), starts
    the int32 kernel cannot hold."""
    from nasch import ParameterError
    from nasch.lifetime import free_flow_lifetime

    kw = dict(length=500, steps=1)
    refusal = r"^cars must be an integer in \[1, 500\] for a lifetime .*, got cars=0$"
    with pytest.raises(ParameterError, match=refusal):
        free_flow_lifetime(5, 0.0, cars=0, **kw)
    with pytest.raises(ParameterError, match=r"got density=0.0001 gives 0 cars$"):
        free_flow_lifetime(5, 0.0, density=0.0001, **kw)
    with pytest.raises(ParameterError, match=r"^vmax must be < 2147483584 with init='random-v"):
        free_flow_lifetime(2**31, 0.0, density=0.15, init="random-velocities", **kw)
    with pytest.raises(ParameterError, match=r"^length must be < 2147483584"):
        free_flow_lifetime(5, 0.0, length=2**31, cars=1, steps=1)


def test_lifetime_replicas_are_checked_against_the_memory(monkeypatch):
    """replicas=10^12 grew without bound; here 20000 replicas on a machine of 1 MiB."""
    from nasch import ParameterError
    from nasch.lifetime import free_flow_lifetime

    monkeypatch.setattr("nasch._limits.machine_memory", lambda: 2**20)
    with pytest.raises(ParameterError, match=r"^replicas=20000 of length=500 with 75 cars needs"):
        free_flow_lifetime(5, 0.0, length=500, density=0.15, steps=1, replicas=20000)


def test_spacetime_start_velocities_fit_the_kernel():
    from nasch import ParameterError
    from nasch.simulate import spacetime

    with pytest.raises(ParameterError, match=r"^vmax must be < 2147483584 with init='random-v"):
        spacetime(2**40, 0.5, length=10, cars=3, init="random-velocities", steps=1)


def test_int_dtype_holds_its_bound():
    from nasch import ParameterError
    from nasch._limits import int_dtype

    assert [int_dtype(t, "x").itemsize for t in (127, 128, 2**15, 2**31 - 1, 2**31)] == [
        1, 2, 4, 4, 8]  # fmt: skip
    with pytest.raises(ParameterError, match=r"^x reach 9223372036854775808, more than int64"):
        int_dtype(2**63, "x")


@pytest.mark.parametrize("command", ["sweep", "reproduce"])
def test_workers_limit(capsys, tmp_path, command):
    out = tmp_path / ("t.csv" if command == "sweep" else "report")
    argv = [command, "--out", str(out), "--workers", "100000"]
    if command == "sweep":
        argv += ["--kind", "mf", "--density", "0.1"]
    _one_line_error(capsys, argv, ["workers", str(max_workers())])
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_sweep_grid_limit(capsys, tmp_path):
    argv = ["sweep", "--kind", "mf", "--p", "0.01:0.99:0.0001", "--density", "0:1:0.0001"]
    argv += ["--out", str(tmp_path / "t.csv"), "--serial"]
    _one_line_error(capsys, argv, ["grid", "points", "1000000"])
    assert list(tmp_path.iterdir()) == []


def test_memory_limit_is_the_machine():
    assert 2**20 < machine_memory() < 2**60


def test_closed_form_huge_ring(capsys):
    argv = ["exact", "--vmax", "1", "--p", "0.5", "--length", str(10**10), "--cars", "3"]
    assert main([*argv, "--closed-form", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["length"] == 10**10 and data["headway_distribution"] is None
    # Independent: the exact rational P_0 = p Z_2(M) / Z_3(M), Z_K(m) from its sum over j.
    p, big_m = Fraction(1, 2), 10**10 - 3

    def z(k, m):
        return sum(
            math.comb(k, j) * p ** (k - j) * (1 - p) ** j * math.comb(m - j + k - 1, k - 1)
            for j in range(k + 1)
        )

    flow = (1 - p) * (1 - p * z(2, big_m) / z(3, big_m)) * Fraction(3, 10**10)
    assert data["flow"] == pytest.approx(float(flow), rel=1e-12)


@pytest.mark.parametrize(
    "length, cars, p",
    [(10, 3, 0.5), (2000, 3, 0.5), (2000, 50, 0.3), (2000, 1000, 0.9), (3000, 2, 0.25)],
)
def test_log_sums_equal_the_distribution(length, cars, p):
    """The large-ring P_0 agrees with the full distribution where both can be computed."""
    p0 = _headway_float(cars, length - cars, p)[0]
    assert _p_zero_log(cars, length - cars, p) == pytest.approx(p0, rel=1e-12)


def test_large_ring_tends_to_the_infinite_flow(capsys):
    length = 10**8
    argv = ["exact", "--vmax", "1", "--p", "0.25", "--length", str(length), "--cars"]
    assert main([*argv, str(length // 2), "--closed-form", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    # Finite-size correction O(1/L).
    assert data["flow"] == pytest.approx(flow_infinite(0.25, 0.5), abs=1e-7)


def test_fft_convolution_equals_the_direct_one(monkeypatch):
    """Large rings below 10^6 headways convolve by FFT; it agrees with the direct sum."""
    import sys

    module = sys.modules["nasch.exact.ring_vmax1"]
    direct = module._headway_float(3000, 2000, 0.3)
    monkeypatch.setattr(module, "DIRECT_WORK", 0)
    fft = module._headway_float(3000, 2000, 0.3)
    assert abs(fft - direct).max() < 1e-14
    assert fft[0] == pytest.approx(direct[0], rel=1e-12)
