"""The reproduction report: which figures and claims, computed from sweeps, written to HTML.

No physics lives here: the sweeps call :mod:`nasch.simulate` and :mod:`nasch.theory`, the
figures come from :mod:`nasch.figures`. :func:`reproduce` is what ``nasch reproduce`` runs.
"""

from __future__ import annotations

from .._extras import needs_extra

# The report needs every optional dependency (sweeps, figures, its HTML template): without
# the extra, importing this package names the extra to install.
with needs_extra("nasch.report"):
    from ._build import ReportResult, reproduce
    from ._claims import CLAIMS, Claim, evaluate_claims
    from ._data import ReportData
    from ._figures import FIGURES, FigureJob
    from ._plan import SIZES, check_size, sweep_plan
    from ._spec import Size, SweepSpec
    from ._stages import report_point

__all__ = [
    "CLAIMS",
    "FIGURES",
    "SIZES",
    "Claim",
    "FigureJob",
    "ReportData",
    "ReportResult",
    "Size",
    "SweepSpec",
    "check_size",
    "evaluate_claims",
    "report_point",
    "reproduce",
    "sweep_plan",
]
