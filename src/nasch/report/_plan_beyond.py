"""Beyond the paper, second part: the sweeps of the VDR theories and of two vmax = 5 models.

They are the sweeps of the VDR theories (vmax = 2), of the phase-separated VDR state
against NaSch (vmax = 5) and of cruise control (vmax = 5).

:func:`nasch.report._plan.sweep_plan` appends :func:`beyond_sweeps` at its end.
"""

from __future__ import annotations

from ..sweeps import Point, grid
from ._spec import Size, SweepSpec, _curve, _sim, curve_only

__all__ = [
    "BEYOND_THEORIES",
    "CC_LAW",
    "CC_P",
    "PS_DENSITY",
    "VDR2_P",
    "beyond_sweeps",
    "cc_densities",
    "cc_law",
    "vdr2_law",
]

#: Theories without options drawn against the VDR and cruise-control simulations, each with
#: the law (pMF only where it can represent it: VDR, not cruise control).
#: COMF takes the law too; the claims read it where the table has it.
BEYOND_THEORIES = ("mf", "pmf", "comf")

#: VDR at vmax = 2: p0 = 0.5 and these p (the theories' test case of the issue; p = 0.5
#: would be NaSch).
VDR2_VMAX, VDR2_P0, VDR2_P = 2, 0.5, (0.1, 0.25)
#: The n of the n-cluster approximation (R2341, where VDR is representable for vmax >= 2),
#: as far as the size computes clusters.
VDR2_CLUSTERS = (2, 3, 4)


def vdr2_law(p: float) -> tuple[float, ...]:
    """Return the VDR law ``(p0, p, p)`` of the vmax = 2 sweep.

    Parameters
    ----------
    p : float
        Braking probability of moving cars.

    Returns
    -------
    tuple of float
        The braking probability per velocity 0..2, ``p0 = 0.5`` at rest.
    """
    return (VDR2_P0,) + (p,) * VDR2_VMAX


def _vdr2_sweep(s: Size) -> list[Point]:
    dens = s.densities()
    ns = [n for n in VDR2_CLUSTERS if n <= max(s.clusters)]
    out: list[Point] = []
    for p in VDR2_P:
        law = dict(braking=vdr2_law(p))
        out += _sim(s, VDR2_VMAX, p, dens, observables=("flow",), **law)
        out += grid(list(BEYOND_THEORIES), VDR2_VMAX, p, _curve(dens), **law)
        out += [pt for n in ns
                for pt in grid("cluster", VDR2_VMAX, p, _curve(dens), n=n, ordering="R2341",
                               **law)]  # fmt: skip
    return out


#: The phase-separated VDR state (Barlovic et al.'s law, vmax = 5, p0 = 0.5, p = 0.01) from
#: a megajam at a density above 1/6, where the free flow cannot last (its lifetime is a few
#: hundred steps, sweep ``vdr_hysteresis``): one jam and a free-flow region; NaSch at the
#: same density and p from a random start.
PS_VMAX, PS_P0, PS_P, PS_DENSITY = 5, 0.5, 0.01, 0.2
PS_LAW = (PS_P0,) + (PS_P,) * PS_VMAX
PS_OBS = ("flow", "detector", "jams")


def _ps_sweep(s: Size) -> list[Point]:
    # One bond sees few passages: four times the steps and at least 16 replicas, as Sec. 4.5.
    run = dict(steps=4 * s.steps, replicas=max(s.replicas, 16), warmup=s.slow_warmup,
               observables=PS_OBS)  # fmt: skip
    return _sim(s, PS_VMAX, PS_P, [PS_DENSITY], braking=PS_LAW, init="megajam", **run) + _sim(
        s, PS_VMAX, PS_P, [PS_DENSITY], init="random", **run
    )


#: Cruise control (Nagel and Paczuski 1995): vmax = 5, p = 0.5 below vmax, p_vmax = 0.
CC_VMAX, CC_P = 5, 0.5


def cc_law(p: float = CC_P, vmax: int = CC_VMAX) -> tuple[float, ...]:
    """Return the cruise-control law: ``p`` below ``vmax``, 0 at ``vmax``.

    Parameters
    ----------
    p : float, default CC_P
        Braking probability below ``vmax``.
    vmax : int, default CC_VMAX
        Maximum velocity.

    Returns
    -------
    tuple of float
        The braking probability per velocity ``0..vmax``.
    """
    return (p,) * vmax + (0.0,)


CC_LAW = cc_law()
#: Low densities added to the size's grid: the gain of cruise control vanishes between
#: c = 0.05 and 0.1 (measured at the quick size), where the grid is coarse.
CC_LOW = {"tiny": (0.05, 0.1, 0.15), "default": tuple(round(0.01 * k, 10) for k in range(1, 16))}


def cc_densities(s: Size) -> list[float]:
    """Return the simulation densities of the cruise-control sweep: the size's and :data:`CC_LOW`.

    Parameters
    ----------
    s : Size
        Report size (its name picks :data:`CC_LOW`, ``"default"`` for one not listed).

    Returns
    -------
    list of float
        The densities, sorted, without repeats.
    """
    low = CC_LOW.get(s.name, CC_LOW["default"])
    return sorted({round(c, 10) for c in s.densities()} | set(low))


def _cc_sweep(s: Size) -> list[Point]:
    """Return both models' simulations (flow only) and MF, NaSch's and with the law.

    MF is in ordering R1234, where cruise control is representable; the n-cluster windows
    of vmax = 5 are too many.
    """
    dens = cc_densities(s)
    mc = dict(observables=("flow",))
    return (
        _sim(s, CC_VMAX, CC_P, dens, **mc)
        + _sim(s, CC_VMAX, CC_P, dens, braking=CC_LAW, **mc)
        + grid("mf", CC_VMAX, CC_P, _curve(dens))
        + grid("mf", CC_VMAX, CC_P, _curve(dens), braking=CC_LAW)
    )


def beyond_sweeps(s: Size) -> list[SweepSpec]:
    """Return the three sweeps of this module at size ``s``.

    Parameters
    ----------
    s : Size
        Report size.

    Returns
    -------
    list of SweepSpec
        ``vdr_vmax2``, ``vdr_phase_separated`` and ``cruise_control``.
    """
    return [
        SweepSpec(
            "vdr_vmax2",
            "Beyond the paper: VDR theories against simulation (vmax=2, p0=0.5, p=0.1, 0.25)",
            _vdr2_sweep(s),
            curve_only(s.densities()),
        ),
        SweepSpec(
            "vdr_phase_separated",
            "Beyond the paper: time headways and distances between stopped cars, "
            f"phase-separated VDR against NaSch (vmax=5, p=0.01, c={PS_DENSITY:g})",
            _ps_sweep(s),
        ),
        SweepSpec(
            "cruise_control",
            "Beyond the paper: cruise control against NaSch (vmax=5, p=0.5)",
            _cc_sweep(s),
            curve_only(cc_densities(s)),
        ),
    ]
