"""Reporting: the runs in MLflow turned into the paper's comparisons.

:mod:`~hcnm_lab.report.stats` (intervals over seeds, verdicts),
:mod:`~hcnm_lab.report.runs` (reading runs and their artifacts back from MLflow),
:mod:`~hcnm_lab.report.report` (summary table, claims, study figures, ``report.md``).
A run's path and probability figures are :mod:`hcnm_lab.figures.run`, shared with tracking.
``python -m hcnm_lab.report --experiment <name> --out <dir>`` writes a report.
"""
