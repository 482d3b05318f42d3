"""The Jinja2 template of the report's index.html.

Kept in a Python module rather than a data file so that it ships with the package without
package-data configuration. The environment that renders it has autoescape on: every
inserted text (claims, numbers, messages, file names) is HTML-escaped; only the CSS below is
part of the template itself.
"""

from __future__ import annotations

__all__ = ["INDEX"]

INDEX = """\
{#- The claims table and the figure list, used by the paper's section and "Beyond". -#}
{% macro claim_table(rows) -%}
<table>
<tr><th>Section</th><th>Claim</th><th>What was computed</th><th>Numbers</th><th>Verdict</th></tr>
{% for c in rows %}
<tr class="{{ c.css }}"><td>{{ c.section }}</td><td>{{ c.claim }}</td><td>{{ c.computed }}</td>
<td>{{ c.numbers }}</td><td>{{ c.verdict }}</td></tr>
{% endfor %}
</table>
{%- endmacro -%}
{% macro figure_list(items) -%}
{% for fig in items %}
<figure id="{{ fig.stem }}">
<h3>{{ fig.title }}</h3>
{% if fig.files %}
<img src="{{ fig.files.png }}" alt="{{ fig.title }}">
<figcaption>{{ fig.caption }} [<a href="{{ fig.files.svg }}">SVG</a> &middot;
<a href="{{ fig.files.png }}">PNG</a> &middot; <a href="{{ fig.files.csv }}">CSV</a>]</figcaption>
{% else %}
<p class="na">{{ fig.caption }}<br>not available: {{ fig.missing }}</p>
{% endif %}
</figure>
{% endfor %}
{%- endmacro -%}
<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>nasch: reproduction of 'The Nagel-Schreckenberg model revisited' (A. Schadschneider)</title>
<style>
body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;width:100%;font-size:90%}
td,th{border:1px solid #bbb;padding:4px 6px;vertical-align:top;text-align:left}
th{background:#eee} figure{margin:1.5em 0} img{max-width:100%;border:1px solid #ddd}
td.num{text-align:right;font-variant-numeric:tabular-nums}
.holds{background:#e3f6e3} .partly{background:#fff4d6} .fails{background:#fbe0e0}
.na{background:#eee;color:#555} .note{background:#fff8e0;padding:.6em;border:1px solid #eb3}
</style>
</head>
<body>
<h1>Reproduction report: the Nagel-Schreckenberg model revisited</h1>
<p>nasch {{ version }} &middot; size <b>{{ size.name }}</b> &middot; base seed {{ seed }}
&middot; {{ executor }} &middot; total {{ seconds }} s</p>
{% if size.note %}<p class="note">{{ size.note }}.</p>{% endif %}

<h2>Claims</h2>
<p>{{ claims|length }} claims: {{ summary }}.</p>
{% if against %}
<p>Where our numbers disagree with the paper, in full or in part:</p>
<ul>
{% for c in against %}
<li><b>{{ c.section }}</b> {{ c.claim }} &mdash; {{ c.verdict }}: {{ c.numbers }}</li>
{% endfor %}
</ul>
{% endif %}
{{ claim_table(claims) }}

{% if misprints is not none %}
<h2 id="misprints">Where the printed formulas are wrong</h2>
<p>Each printed formula and its correction, evaluated now at the stated point and compared
with a reference computed by another route; "misprint": the printed value is off the
reference by more than the tolerance and the corrected one lies within it. Two rows are
checks, not misprints: the two printed vmax=2 mean-field flows, and the finite-ring COMF,
which is not the exact finite-ring result.</p>
<table>
<tr><th>Section</th><th>Quantity</th><th>As printed</th><th>Corrected</th><th>Check</th>
<th>Point</th><th>Numbers</th><th>Verdict</th></tr>
{% for m in misprints %}
<tr class="{{ m.css }}"><td>{{ m.section }}</td><td>{{ m.quantity }}</td><td>{{ m.printed }}</td>
<td>{{ m.corrected }}</td><td>{{ m.check }}</td><td>{{ m.point }}</td><td>{{ m.numbers }}</td>
<td>{{ m.verdict }}</td></tr>
{% endfor %}
</table>
{% endif %}

<h2>Figures</h2>
{{ figure_list(figures) }}

{% if beyond_claims or beyond_figures %}
<h2 id="beyond">Beyond the paper</h2>
<p>Models the paper points to (Secs. 3 and 4.5) and that nasch simulates with the same
engine: statements computed here, not taken from the paper.</p>
{% if beyond_claims %}
{{ claim_table(beyond_claims) }}
{% endif %}
{{ figure_list(beyond_figures) }}
{% endif %}

<h2>Sweeps</h2>
<table>
<tr><th>Sweep</th><th>Purpose</th><th>Parameters</th><th>Points</th><th>Cached</th>
<th>Computed</th><th>Failed points</th><th>Wall time (s)</th><th>Compute time (s, sum)</th>
<th>Ran on</th><th>Table</th></tr>
{% for s in sweeps %}
<tr><td>{{ s.name }}</td><td>{{ s.purpose }}</td><td>{{ s.parameters }}</td>
<td class="num">{{ s.points }}</td><td class="num">{{ s.cached }}</td>
<td class="num">{{ s.computed }}</td><td>{{ s.failed }}</td>
<td class="num">{{ s.seconds }}</td><td class="num">{{ s.compute_seconds }}</td>
<td>{{ s.executor }}</td>
<td>{% if s.table %}<a href="{{ s.table }}">CSV</a>{% else %}{{ s.missing }}{% endif %}</td></tr>
{% endfor %}
</table>

<h2>Parameters</h2>
<table>
{% for key, value in size.items() %}
<tr><th>{{ key }}</th><td>{{ value }}</td></tr>
{% endfor %}
</table>

<h2>Files</h2>
<ul>
{% for name, path in files.items() %}
<li><a href="{{ path }}">{{ name }}</a></li>
{% endfor %}
</ul>
</body>
</html>
"""
