"""The point kind ``xi_envelope``: the correlation length at c = 1/(vmax+1) (Sec. 4.3).

A point runs ``groups`` independent simulations (seeds spawned from the point's seed); the
groups' mean C(r) are the samples of both estimators: the package's fit of ln|C(r)| over
every r (:func:`nasch.observables.correlation_length`, right for vmax = 1, where |C(r)| is
one exponential) and the envelope of the peaks C(k (vmax+1)) (right for every vmax;
:func:`nasch.observables.envelope.envelope_correlation_length`). Both errors are jackknife
over the groups. A sweep point like every other, cached and resumable; the report's fits of
these rows are in :mod:`nasch.report._xi`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._results import column
from ._points import Point

__all__ = ["XI_ENV", "evaluate_xi"]

XI = column("correlation_length")
#: Column of the envelope estimate (``_stderr`` beside it) and of its fit range.
XI_ENV = "xi_envelope"


def evaluate_xi(point: Point, seed: int) -> dict[str, Any]:
    """Compute the row of one :data:`XI_KIND` point (module docstring).

    Parameters
    ----------
    point : Point
        The point; its options are those of :func:`nasch.simulate.simulate` plus
        ``groups``, the number of independent simulations.
    seed : int
        The point's seed; the groups' seeds are spawned from it.

    Returns
    -------
    dict
        Flow (mean over the groups) and its error, both correlation lengths with errors,
        the envelope's fit range ``xi_envelope_r``, ``drift_flow``, the group drift of
        largest magnitude (a point relaxed only if every group did), ``density_used`` and,
        where a simulation warned, ``warnings``.
    """
    # The engine and its observables with the first point that needs them, as for the
    # sweeps' other simulation kinds: importing the sweeps does not load numba.
    from ..observables import correlation_length
    from ..observables.envelope import envelope_correlation_length
    from ..simulate import simulate

    opts = dict(point.options)
    groups = int(opts.pop("groups"))
    children = np.random.SeedSequence(seed).spawn(groups)
    corr, flows, drifts, warnings = [], [], [], []
    for child in children:
        res = simulate(
            point.vmax, point.p, density=point.density, seed=child,
            observables=["flow", "correlation"], **opts,
        )  # fmt: skip
        corr.append(np.asarray(res.correlation.value, float))
        flows.append(float(res.flow.value))
        drifts.append(float(res.drift["flow"]))
        warnings += list(res.warnings)
    corr = np.asarray(corr)
    env, last = envelope_correlation_length(corr, point.vmax + 1)
    pkg = correlation_length(corr)
    worst = drifts[int(np.nanargmax(np.abs(drifts)))] if np.isfinite(drifts).any() else np.nan
    row = {
        "flow": float(np.mean(flows)),
        "flow_stderr": float(np.std(flows, ddof=1) / np.sqrt(groups)),
        XI: float(pkg.value),
        f"{XI}_stderr": float(pkg.stderr),
        XI_ENV: float(env.value),
        f"{XI_ENV}_stderr": float(env.stderr),
        f"{XI_ENV}_r": last,
        "drift_flow": float(worst),
        "density_used": round(point.density * point.option("length")) / point.option("length"),
    }
    if warnings:
        row["warnings"] = "; ".join(dict.fromkeys(warnings))
    return row
