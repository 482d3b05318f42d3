"""The report's index.html: figures, claims table, sweeps and their run times."""

from __future__ import annotations

from html import escape
from typing import Any

__all__ = ["render_index"]

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;width:100%;font-size:90%}
td,th{border:1px solid #bbb;padding:4px 6px;vertical-align:top;text-align:left}
th{background:#eee} figure{margin:1.5em 0} img{max-width:100%;border:1px solid #ddd}
.holds{background:#e3f6e3} .partly{background:#fff4d6} .fails{background:#fbe0e0}
.na{background:#eee;color:#666} .note{background:#fff8e0;padding:.6em;border:1px solid #eb3}
"""


def _verdict_class(verdict: str) -> str:
    if verdict.startswith("not available"):
        return "na"
    return {"holds": "holds", "partly": "partly", "does not hold": "fails"}.get(verdict, "")


def render_index(
    *,
    version: str,
    size: dict[str, Any],
    seed: int,
    executor: str,
    seconds: float,
    figures: list[dict[str, Any]],
    claims: list[Any],
    sweeps: list[dict[str, Any]],
    files: dict[str, str],
) -> str:
    """The HTML text. ``figures``: dicts with stem, title, caption and either ``files``
    (png, svg, csv: paths relative to the report) or ``missing`` (the reason)."""
    e = escape
    out = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<title>nasch: reproduction of 'The Nagel-Schreckenberg model revisited' "
        "(A. Schadschneider)</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>Reproduction report: the Nagel-Schreckenberg model revisited</h1>",
        f"<p>nasch {e(version)} &middot; size <b>{e(size['name'])}</b> &middot; base seed "
        f"{seed} &middot; {e(executor)} &middot; total {seconds:.1f} s</p>",
    ]
    if size.get("note"):
        out.append(f"<p class='note'>{e(size['note'])}.</p>")
    counts: dict[str, int] = {}
    for c in claims:
        key = "not available" if c.verdict.startswith("not available") else c.verdict
        counts[key] = counts.get(key, 0) + 1
    summary = ", ".join(f"{v} {e(k)}" for k, v in counts.items())
    out += [
        "<h2>Claims</h2>",
        f"<p>{len(claims)} claims: {summary}.</p>",
    ]
    against = [c for c in claims if c.verdict in ("does not hold", "partly")]
    if against:
        out.append("<p>Where our numbers disagree with the paper, in full or in part:</p><ul>")
        out += [
            f"<li><b>{e(c.section)}</b> {e(c.claim)} &mdash; {e(c.verdict)}: {e(c.numbers)}</li>"
            for c in against
        ]
        out.append("</ul>")
    out += [
        "<table><tr><th>Section</th><th>Claim</th><th>What was computed</th>"
        "<th>Numbers</th><th>Verdict</th></tr>",
    ]
    for c in claims:
        out.append(
            f"<tr class='{_verdict_class(c.verdict)}'><td>{e(c.section)}</td><td>{e(c.claim)}</td>"
            f"<td>{e(c.computed)}</td><td>{e(c.numbers)}</td><td>{e(c.verdict)}</td></tr>"
        )
    out.append("</table>")
    out.append("<h2>Figures</h2>")
    for fig in figures:
        out.append(f"<figure id='{e(fig['stem'])}'><h3>{e(fig['title'])}</h3>")
        if "files" in fig:
            f = fig["files"]
            out.append(f"<img src='{e(f['png'])}' alt='{e(fig['title'])}'>")
            links = " &middot; ".join(
                f"<a href='{e(f[k])}'>{k.upper()}</a>" for k in ("svg", "png", "csv")
            )
            out.append(f"<figcaption>{e(fig['caption'])} [{links}]</figcaption>")
        else:
            out.append(
                f"<p class='na'>{e(fig['caption'])}<br>not available: {e(fig['missing'])}</p>"
            )
        out.append("</figure>")
    out += [
        "<h2>Sweeps</h2>",
        "<table><tr><th>Sweep</th><th>Purpose</th><th>Parameters</th><th>Points</th>"
        "<th>Cached</th><th>Computed</th><th>Failed points</th><th>Wall time (s)</th>"
        "<th>Compute time (s, sum)</th><th>Ran on</th><th>Table</th></tr>",
    ]
    for s in sweeps:
        link = f"<a href='{e(s['table'])}'>CSV</a>" if s.get("table") else e(s.get("missing", ""))
        out.append(
            f"<tr><td>{e(s['name'])}</td><td>{e(s['purpose'])}</td>"
            f"<td>{e(s.get('parameters', ''))}</td><td>{s['points']}</td>"
            f"<td>{s.get('cached', '')}</td><td>{s.get('computed', '')}</td>"
            f"<td>{e(str(s.get('failed', '')))}</td><td>{s.get('seconds', 0):.1f}</td>"
            f"<td>{s.get('compute_seconds', 0):.1f}</td><td>{e(s.get('executor', ''))}</td>"
            f"<td>{link}</td></tr>"
        )
    out.append("</table>")
    out.append("<h2>Parameters</h2><table>")
    for k, v in size.items():
        out.append(f"<tr><th>{e(k)}</th><td>{e(str(v))}</td></tr>")
    out.append("</table><h2>Files</h2><ul>")
    for name, path in files.items():
        out.append(f"<li><a href='{e(path)}'>{e(name)}</a></li>")
    out.append("</ul></body></html>\n")
    return "\n".join(out)
