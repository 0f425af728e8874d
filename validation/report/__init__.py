"""The model-vs-FEA-vs-experiment report (``pasoro report``): one self-contained HTML page.

``build_report(ReportOptions(out_dir=...), progress)`` gathers the sources
(:mod:`validation.report.fea_source`, :mod:`~validation.report.model_source`,
:mod:`~validation.report.paper`, :mod:`~validation.report.rig_source`), compares them
(:mod:`~validation.report.curves`), draws (:mod:`~validation.report.figures`,
:mod:`~validation.report.renders`) and writes ``index.html``, ``report.json`` and
``figures/`` (:mod:`~validation.report.page`).
"""

from validation.report.build import ReportOptions, ReportResult, build_report

__all__ = ["ReportOptions", "ReportResult", "build_report"]
