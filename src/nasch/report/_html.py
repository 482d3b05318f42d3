"""The report's index.html, rendered from a Jinja2 template with autoescape on.

:func:`render_index` turns the report's results into plain rows of text (numbers formatted,
missing fields empty) and renders :data:`._template.INDEX` with them; the template escapes
every inserted text, so a claim, message or file name cannot inject markup.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .._extras import needs_extra
from ._template import INDEX

__all__ = ["BEYOND", "render_index"]

#: Prefix of the claim sections and figure titles of the section "Beyond the paper".
BEYOND = "Beyond"

#: Row colour of each verdict on the page.
_VERDICT_CSS = {"holds": "holds", "partly": "partly", "does not hold": "fails"}


def _template():
    # jinja2 ships with dask's distributed, a dependency of the report; imported here so that
    # importing nasch.report stays cheap (reproduce() checks for it before its sweeps).
    with needs_extra("nasch.report.reproduce"):
        import jinja2

    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined)
    return env.from_string(INDEX)


def _field(obj: Any, name: str, default: Any = None) -> Any:
    """``obj[name]`` of a mapping, else ``obj.name``; ``default`` when absent."""
    if isinstance(obj, Mapping):
        return obj.get(name, default)
    return getattr(obj, name, default)


#: Verdicts that carry their reason after a colon; the row is not judged (grey on the page).
_UNJUDGED = ("not available", "not relaxed", "not resolved at this size")


def _verdict_key(verdict: str) -> str:
    return next((key for key in _UNJUDGED if verdict.startswith(key)), verdict)


def _claim_row(claim: Any) -> dict[str, str]:
    row = {k: str(_field(claim, k, "")) for k in ("section", "claim", "computed", "numbers")}
    verdict = str(claim.verdict)
    css = "na" if _verdict_key(verdict) in _UNJUDGED else _VERDICT_CSS.get(verdict, "")
    return {**row, "verdict": verdict, "css": css}


def _figure_row(fig: Any) -> dict[str, Any]:
    fields = ("stem", "title", "caption", "missing")
    return {**{k: str(_field(fig, k) or "") for k in fields}, "files": _field(fig, "files")}


def _misprint_row(row: Mapping[str, Any]) -> dict[str, str]:
    text = ("section", "quantity", "printed", "corrected", "check", "point", "numbers")
    verdict = str(row.get("verdict", ""))
    css = {"misprint": "fails", "not exact": "partly", "correct as printed": "holds"}
    return {**{k: str(row.get(k, "")) for k in text}, "verdict": verdict,
            "css": css.get(verdict, "na")}  # fmt: skip


def _sweep_row(sweep: Mapping[str, Any]) -> dict[str, str]:
    text = ("name", "purpose", "parameters", "points", "cached", "computed", "failed",
            "executor", "table", "missing")  # fmt: skip
    row = {k: "" if sweep.get(k) is None else str(sweep[k]) for k in text}
    for k in ("seconds", "compute_seconds"):
        row[k] = f"{sweep.get(k) or 0:.1f}"
    return row


def render_index(
    *,
    version: str,
    size: dict[str, Any],
    seed: int,
    executor: str,
    seconds: float,
    figures: list[Any],
    claims: list[Any],
    sweeps: list[dict[str, Any]],
    files: dict[str, str],
    misprints: list[Mapping[str, Any]] | None = None,
) -> str:
    """Render the report's HTML text.

    Parameters
    ----------
    version, size, seed, executor, seconds
        The header: package version, :meth:`Size.to_dict`, base seed, where the sweeps ran
        and the total run time.
    figures : list
        :class:`~nasch.report._stages.FigureOutcome` or dicts with ``stem``, ``title``,
        ``caption`` and either ``files`` (``png``, ``svg``, ``csv``: paths relative to the
        report) or ``missing`` (the reason).
    claims : list of Claim
        Those whose section starts with :data:`BEYOND` (and the figures whose title does)
        are shown in the section "Beyond the paper", the others in "Claims" and "Figures".
    sweeps : list of dict
        The rows of ``sweeps.csv``.
    files : dict
        Link text -> path of the report's other files.
    misprints : list of dict, optional
        The rows of ``misprints.csv`` (section "Where the printed formulas are wrong");
        left out when ``None``.

    Returns
    -------
    str
        The page; every inserted text is HTML-escaped.
    """
    rows = [_claim_row(c) for c in claims]
    # Claims whose section and figures whose title start with "Beyond" go to the section
    # "Beyond the paper" (models the paper points to, not statements of the paper).
    beyond_claims = [r for r in rows if r["section"].startswith(BEYOND)]
    rows = [r for r in rows if not r["section"].startswith(BEYOND)]
    figs = [_figure_row(f) for f in figures]
    beyond_figures = [f for f in figs if f["title"].startswith(BEYOND)]
    figs = [f for f in figs if not f["title"].startswith(BEYOND)]
    counts: dict[str, int] = {}
    for row in rows:
        counts[_verdict_key(row["verdict"])] = counts.get(_verdict_key(row["verdict"]), 0) + 1
    return _template().render(
        version=version,
        size={k: str(v) for k, v in size.items()},
        seed=seed,
        executor=executor,
        seconds=f"{seconds:.1f}",
        summary=", ".join(f"{n} {k}" for k, n in counts.items()),
        claims=rows,
        against=[r for r in rows if r["verdict"] in ("does not hold", "partly")],
        figures=figs,
        beyond_claims=beyond_claims,
        beyond_figures=beyond_figures,
        sweeps=[_sweep_row(s) for s in sweeps],
        files=files,
        misprints=None if misprints is None else [_misprint_row(m) for m in misprints],
    )
