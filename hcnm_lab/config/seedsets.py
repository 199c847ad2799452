"""Which seeds are for tuning and which for reported numbers: the two never overlap.

Every number this project reports (the paper sweep, ``bench learning``, the study, the
held-out scenes) comes from seeds below :data:`TUNING_FIRST`; every tuning study
(:mod:`hcnm_lab.tune`) draws its seeds from :data:`TUNING_FIRST` up. Each side refuses the
other's seeds, so a tuned default is always checked on seeds its tuning never saw.
"""

from __future__ import annotations

from collections.abc import Iterable

from hcnm_lab.core.errors import UserError

#: The first tuning seed; tuning seeds are [TUNING_FIRST, TUNING_END).
TUNING_FIRST = 100_000
TUNING_END = 1_000_000


def _span(seeds: Iterable[int]) -> tuple[int, int] | None:
    s = list(seeds)
    return (min(s), max(s)) if s else None


def check_tuning_seeds(seeds: Iterable[int], who: str = "tune") -> None:
    """Raise a one-line :class:`UserError` unless every seed is a tuning seed."""
    span = _span(seeds)
    if span and not (span[0] >= TUNING_FIRST and span[1] < TUNING_END):
        raise UserError(f"{who}: seeds {span[0]}-{span[1]} are not tuning seeds; tuning uses "
                        f"seeds {TUNING_FIRST}-{TUNING_END - 1} only, so that no reported "
                        "number rests on a seed that tuning saw (hcnm_lab/config/seedsets.py)")


def check_report_seeds(seeds: Iterable[int], who: str = "report") -> None:
    """Raise a one-line :class:`UserError` if any seed is a tuning seed."""
    tuned = [s for s in seeds if TUNING_FIRST <= s < TUNING_END]
    if tuned:
        raise UserError(f"{who}: seeds {min(tuned)}-{max(tuned)} are tuning seeds "
                        f"({TUNING_FIRST}-{TUNING_END - 1}); report numbers from seeds below "
                        f"{TUNING_FIRST} (hcnm_lab/config/seedsets.py)")
