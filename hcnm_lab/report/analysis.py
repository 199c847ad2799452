"""Everything the report shows, as data: :class:`Analysis` and :func:`analyse`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from hcnm_lab.report.aggregate import across_scenes, improvements
from hcnm_lab.report.claims import ClaimResult, claims
from hcnm_lab.report.sections import Section
from hcnm_lab.report.tables import comparisons, summarize, transfer_comparison


@dataclass
class Analysis:
    """Everything the report shows, as data."""

    runs: pd.DataFrame
    summary: pd.DataFrame
    claims: list[ClaimResult]
    comparisons: pd.DataFrame
    transfer: pd.DataFrame = field(default_factory=pd.DataFrame)
    #: The learners over each set of scenes (:func:`hcnm_lab.report.aggregate.across_scenes`).
    across: pd.DataFrame = field(default_factory=pd.DataFrame)
    #: P(X > Y) between each pair (:func:`hcnm_lab.report.aggregate.improvements`).
    improvements: pd.DataFrame = field(default_factory=pd.DataFrame)
    figures: dict[str, Path] = field(default_factory=dict)
    representatives: pd.DataFrame | None = None
    problems: list[str] = field(default_factory=list)
    sections: list[Section] = field(default_factory=list)


def analyse(runs: pd.DataFrame) -> Analysis:
    """Summary, claims and comparisons of ``runs`` (no files written)."""
    return Analysis(runs, summarize(runs), claims(runs), comparisons(runs),
                    transfer_comparison(runs), across_scenes(runs), improvements(runs))
