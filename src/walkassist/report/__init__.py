"""Report: the paper's figures from our runs, the findings compared with the paper's, ``report.md``.

``write_report(results, directory)`` writes every figure (PNG and PDF by default),
``report.md`` and ``findings.json`` from a :class:`StudyResults` (built by
:mod:`walkassist.study.results`); the ``report`` stage of :mod:`walkassist.study` calls it.
"""

from .figures import make_figures
from .markdown import (
           PAPER_FINDINGS,
           Finding,
           compare_findings,
           render_report,
           write_report,
)
from .results import CASES, StudyResults, cycle_percent, window_integral

__all__ = ["CASES", "Finding", "PAPER_FINDINGS", "StudyResults", "compare_findings", "cycle_percent",
           "make_figures", "render_report", "window_integral", "write_report"]
