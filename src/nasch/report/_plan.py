"""What the report computes: run sizes and the sweeps behind every figure and claim."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ..params import ParameterError
from ..sweeps import Point, grid

__all__ = ["SIZES", "Size", "SweepSpec", "check_size", "describe", "sweep_plan"]


@dataclass(frozen=True)
class Size:
    """Monte Carlo effort of one report size.

    ``length`` cells per ring, ``warmup`` discarded steps, ``steps`` measured steps,
    ``replicas`` independent rings per point (the error bars come from them); ``slow_warmup``
    replaces ``warmup`` at p <= 0.01 and at p = 0, where relaxation is slow. ``step`` is the
    density spacing of the fundamental diagrams; ``xi_p`` the braking probabilities of the
    correlation-length simulation.
    """

    name: str
    length: int
    warmup: int
    steps: int
    replicas: int
    slow_warmup: int
    step: float
    xi_p: tuple[float, ...]
    clusters: tuple[int, ...] = (1, 2, 3, 4, 5)
    spacetime: tuple[int, int] = (100, 150)  # cells, steps shown
    note: str = field(default="", compare=False)

    def densities(self) -> list[float]:
        """Fundamental-diagram densities ``step, 2 step, ..., 1 - step`` (0.2 and 0.5 always
        included: the jam-size and correlation-length figures use them)."""
        n = round(1 / self.step)
        values = {round(k / n, 10) for k in range(1, n)} | {0.2, 0.5}
        return sorted(values)

    def to_dict(self) -> dict:
        return asdict(self)


SIZES = {
    "tiny": Size(
        "tiny", length=200, warmup=500, steps=1000, replicas=4, slow_warmup=1000, step=0.25,
        xi_p=(0.05, 0.2), clusters=(1, 2, 3), spacetime=(60, 60),
        note="smoke-test size: rings of 200 cells, 4 x 1000 measured steps, 4 densities "
        "(8 at vmax=1), clusters n <= 3; the numbers are rough",
    ),
    "quick": Size(
        "quick", length=1000, warmup=4000, steps=10000, replicas=8, slow_warmup=20000,
        step=0.05, xi_p=(0.02, 0.05, 0.1, 0.2, 0.5),
        note="quick size: rings of 1000 cells, 8 replicas x 10000 measured steps per point "
        "(warm-up 4000, 20000 at p <= 0.01), density spacing 0.05",
    ),
    "full": Size(
        "full", length=2000, warmup=10000, steps=50000, replicas=16, slow_warmup=50000,
        step=0.025, xi_p=(0.01, 0.02, 0.05, 0.1, 0.2, 0.5),
        note="full size: rings of 2000 cells, 16 replicas x 50000 measured steps per point "
        "(warm-up 10000, 50000 at p <= 0.01), density spacing 0.025",
    ),
}  # fmt: skip


def check_size(size: str | Size) -> Size:
    """A :class:`Size` from its name (``"tiny"``, ``"quick"``, ``"full"``)."""
    if isinstance(size, Size):
        return size
    if size not in SIZES:
        raise ParameterError(f"size must be one of {', '.join(SIZES)}, got {size!r}")
    return SIZES[size]


@dataclass(frozen=True)
class SweepSpec:
    """One sweep of the report: its name, what it is for, and its points."""

    name: str
    purpose: str
    points: list[Point]


def _sim(size: Size, vmax, p, densities, **extra) -> list[Point]:
    slow = np.all(np.asarray(p, float) <= 0.01)
    opts = dict(
        length=size.length,
        warmup=size.slow_warmup if slow else size.warmup,
        steps=size.steps,
        replicas=size.replicas,
        observables=OBSERVABLES,
    )
    opts.update(extra)
    return grid("simulate", vmax, p, densities, **opts)


def _cluster(vmax: int, p: float, densities, ns, ordering: str = "R2341") -> list[Point]:
    # The ordering is explicit so that both variants can live in one sweep table.
    return [pt for n in ns for pt in grid("cluster", vmax, p, densities, n=n, ordering=ordering)]


#: The observables the figures and claims read (the density correlation only where needed:
#: its exponential fit is meaningless at p = 0 and p = 1).
OBSERVABLES = ("flow", "detector", "headway", "jams", "clusters")
#: Densities of the headway distributions of Fig. 6 (vmax=1 left, vmax=5 right).
HEADWAY_V1 = (0.1, 0.3, 0.5, 0.7, 0.9)
HEADWAY_V5 = (0.05, 0.1, 0.15, 0.2, 0.3, 0.5)
#: Space-time diagrams and the p = 0, 1 limits.
SPACETIME_P = (0.0, 0.1, 0.5, 0.75, 1.0)
SPACETIME_VMAX, SPACETIME_DENSITY = 2, 0.3
P0_VMAX = 5
JAM = dict(vmax=2, p=0.75, density=0.2)
#: Parallel vs random-sequential update (Secs. 3.1, 3.4, 4.1): vmax = 1 and 2 at p = 1/2.
UPDATE_VMAX, UPDATE_P = (1, 2), 0.5
#: Their theory curves: c = 0, 1 and every multiple of 0.005 that is not one of 0.025 (160
#: more), so that no theory point repeats one of another sweep (whose densities are multiples
#: of 0.025 at every size).
UPDATE_THEORY = tuple(round(k / 200, 10) for k in range(201) if k % 5 or k in (0, 200))
#: Their simulation densities, taken from the theory grid (each claim compares at equal
#: densities), with c L an integer at every size's ring length (a multiple of 200).
UPDATE_DENSITIES = {
    "tiny": (0.11, 0.31, 0.49, 0.69, 0.89),
    "quick": tuple(round(0.06 + 0.1 * k, 10) for k in range(10)),
    "full": tuple(round(0.03 + 0.05 * k, 10) for k in range(20)),
}


#: Replicas of these simulations: their claims test exactness point by point in standard
#: errors, and an error estimated from 4 replicas (3 degrees of freedom) exceeds 4 s.e. with
#: 3 % chance per point; from 16, with 0.1 %. The measured steps shrink to keep the cost.
UPDATE_REPLICAS = 16


def _update_sweep(s: Size) -> list[Point]:
    """Both updates at ``UPDATE_VMAX``, flow only; MF at both, exact and pMF at vmax = 1."""
    dens = list(UPDATE_DENSITIES.get(s.name, UPDATE_DENSITIES["quick"]))
    grid_ = list(UPDATE_THEORY)
    steps = max(s.steps * s.replicas // UPDATE_REPLICAS, 1000)
    mc = dict(observables=("flow",), replicas=UPDATE_REPLICAS, steps=steps)
    # Parallel points leave ``update`` out (the default), as every other sweep does.
    return (
        _sim(s, list(UPDATE_VMAX), UPDATE_P, dens, **mc)
        + _sim(s, list(UPDATE_VMAX), UPDATE_P, dens, **mc, update="random-sequential")
        + grid("mf", list(UPDATE_VMAX), UPDATE_P, grid_)
        + grid(["exact", "pmf"], 1, UPDATE_P, grid_)
    )


#: VDR of Barlovic, Santen, Schadschneider, Schreckenberg, EPJ B 5, 793 (1998): vmax = 5,
#: p0 = 0.5 (slow to start), p = 0.01. The branches differ from about c = 0.1 (the density
#: of the jam's outflow) to 1/6 (gaps >= vmax; above it a stopped car appears within a few
#: hundred steps); both ends were measured on rings of 500 to 1000 cells.
VDR_VMAX, VDR_P0, VDR_P = 5, 0.5, 0.01
VDR_LAW = (VDR_P0,) + (VDR_P,) * VDR_VMAX
#: Run per size (the warm-up is the size's ``slow_warmup``, as for every run at p <= 0.01):
#: the free-flow branch is metastable, so its flow depends on the observation time
#: ``warmup + steps``; its lifetime is measured over the same time.
VDR_RUN = {
    "tiny": dict(length=500, steps=2000, replicas=4),
    "quick": dict(length=1000, steps=5000, replicas=8),
    "full": dict(length=2000, steps=20000, replicas=16),
}
VDR_DENSITIES = {
    "tiny": (0.05, 0.14, 0.18, 0.25),
    "quick": tuple(sorted({round(0.02 * k, 10) for k in range(1, 16)} | {0.15, 0.17})),
    "full": tuple(round(0.01 * k, 10) for k in range(1, 31)),
}
#: Replicas of the lifetime: at c > 1/6 a few hundred steps each, so many are cheap; they
#: resolve the lifetime's fall with density (the exponential's s.e. is mean / sqrt(n)).
VDR_LIFETIME_REPLICAS = {"tiny": 64, "quick": 16, "full": 32}
#: The starts of the two branches: upper (free flow) and lower (one compact jam).
VDR_INITS = ("free-flow", "megajam")


def _vdr_sweep(s: Size) -> list[Point]:
    """Both VDR branches, NaSch at the same p (random start) and the free-flow lifetime."""
    run = dict(VDR_RUN.get(s.name, VDR_RUN["quick"]), warmup=s.slow_warmup)
    dens = list(VDR_DENSITIES.get(s.name, VDR_DENSITIES["quick"]))
    mc = dict(run, observables=("flow",))
    law = dict(braking=VDR_LAW)
    life = dict(length=run["length"], steps=run["warmup"] + run["steps"],
                replicas=VDR_LIFETIME_REPLICAS.get(s.name, 16))  # fmt: skip
    return (
        [pt for init in VDR_INITS
         for pt in grid("simulate", VDR_VMAX, VDR_P, dens, **mc, **law, init=init)]
        + grid("simulate", VDR_VMAX, VDR_P, dens, **mc)
        + grid("lifetime", VDR_VMAX, VDR_P, dens, **life, **law)
    )  # fmt: skip


def sweep_plan(size: str | Size) -> list[SweepSpec]:
    """Every sweep of the report at ``size``, in the order they run."""
    s = check_size(size)
    dens = s.densities()
    v1 = sorted(set(dens) | set(HEADWAY_V1))
    return [
        SweepSpec(
            "vmax1_p0.5",
            "Fig. 3, Fig. 6 left, vmax=1 claims",
            _sim(s, 1, 0.5, v1)
            + grid(["exact", "mf", "pmf", "comf"], 1, 0.5, v1)
            + _cluster(1, 0.5, v1, (2, 3)),
        ),
        SweepSpec(
            "vmax2_p0.5",
            "Figs. 4 and 5 (vmax=2, p=1/2)",
            _sim(s, 2, 0.5, dens)
            + grid(["mf", "pmf", "comf"], 2, 0.5, dens)
            + _cluster(2, 0.5, dens, s.clusters),
        ),
        SweepSpec(
            "vmax2_p0.1",
            "Figs. 7 and 8 (vmax=2, p=0.1)",
            _sim(s, 2, 0.1, dens)
            + grid(["mf", "pmf", "comf"], 2, 0.1, dens)
            + _cluster(2, 0.1, dens, (2, 3)),
        ),
        SweepSpec(
            "vmax2_p0.01",
            "Fig. 9 (3-cluster probabilities, p=0.01)",
            _sim(s, 2, 0.01, dens)
            + grid("comf", 2, 0.01, dens)
            + _cluster(2, 0.01, dens, (2, 3))
            # The cluster factorisation differs between the two orderings (Sec. 3.2).
            + _cluster(2, 0.01, dens, (3,), ordering="R1234"),
        ),
        SweepSpec(
            "vmax2_p0.75",
            "Fig. 10 (p=0.75) and the jam-size distribution",
            _sim(s, 2, 0.75, dens) + grid("comf", 2, 0.75, dens) + _cluster(2, 0.75, dens, (2, 3)),
        ),
        SweepSpec(
            "vmax5_p0.5",
            "Fig. 6 right (headways, vmax=5)",
            _sim(s, 5, 0.5, HEADWAY_V5) + grid("comf", 5, 0.5, HEADWAY_V5),
        ),
        SweepSpec(
            "p0",
            "Sec. 5.1: p=0 from random and homogeneous starts",
            _sim(s, P0_VMAX, 0.0, dens, init="random")
            + _sim(s, P0_VMAX, 0.0, dens, init="homogeneous")
            + grid("deterministic", P0_VMAX, 0.0, sorted(set(dens) | {1 / (P0_VMAX + 1)})),
        ),
        SweepSpec(
            "p1",
            "Sec. 5.2: p=1 from random starts",
            # Velocities 0 would be frozen at p=1 from the start: draw them at random.
            _sim(s, 2, 1.0, dens, init="random-velocities")
            + grid("deterministic", 2, 1.0, sorted(set(dens) | {1 / 3})),
        ),
        SweepSpec(
            "xi_vmax1",
            "Sec. 4.3: correlation length at c=1/2",
            _sim(s, 1, list(s.xi_p), 0.5, observables=(*OBSERVABLES, "correlation")),
        ),
        SweepSpec(
            "update",
            "Secs. 3.1, 3.4, 4.1: parallel vs random-sequential update (vmax=1, 2)",
            _update_sweep(s),
        ),
        SweepSpec(
            "vdr_hysteresis",
            "Beyond the paper: VDR metastability and hysteresis (vmax=5, p0=0.5, p=0.01)",
            _vdr_sweep(s),
        ),
    ]


def describe(points: list[Point]) -> str:
    """One line with the parameters of a sweep: methods, vmax, p, densities, MC options."""
    if not points:
        return ""
    kinds = sorted({pt.kind if pt.kind != "cluster" else f"cluster n={pt.option('n')}"
                    for pt in points})  # fmt: skip
    dens = sorted({pt.density for pt in points})
    parts = [
        ", ".join(kinds),
        "vmax " + ",".join(str(v) for v in sorted({pt.vmax for pt in points})),
        "p " + ",".join(f"{q:g}" for q in sorted({pt.p for pt in points})),
        f"{len(dens)} densities {dens[0]:g}..{dens[-1]:g}",
    ]
    sims = [pt for pt in points if pt.kind == "simulate"]
    if sims:
        opts = {k: sorted({str(pt.option(k)) for pt in sims}) for k in
                ("length", "warmup", "steps", "replicas", "init")}  # fmt: skip
        parts.append("simulation " + ", ".join(
            f"{k}={'/'.join(v)}" for k, v in opts.items() if v != ["None"]))  # fmt: skip
    return "; ".join(parts)
