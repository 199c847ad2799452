"""Extra report sections from plugins: the extension point of ``report.md``.

A plugin registers a callable in :data:`hcnm_lab.core.registry.REPORT_SECTIONS`::

    from hcnm_lab.core.registry import REPORT_SECTIONS

    @REPORT_SECTIONS.register("my_section")
    def my_section(runs, out_dir, context):
        '''One line that says what the section shows.'''
        mine = runs[runs["scene"] == "my_scene"]
        if mine.empty:
            return []
        png = out_dir / "my_figure.png"
        ...  # read what it needs with hcnm_lab.report.runs (context.uri), save png
        return [Section("My figure", "Some *markdown*.", [png])]

:func:`hcnm_lab.report.report.write_report` calls every registered section, in name
order, after its own content and appends what they return to ``report.md``. ``runs`` is
the frame of the selected runs (:func:`hcnm_lab.report.runs.load_runs`; a run's params
are in its ``config`` column). ``out_dir`` is where the report is being written (a
folder inside the report's, whose files are moved into it once the whole report is
written): a section saves its files there and names them in its :class:`Section`. A
section that finds none of its runs returns ``[]``; one that fails is reported as a
provenance warning, so one plugin cannot sink the report.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd


@dataclass(frozen=True)
class Section:
    """One block of ``report.md``.

    Attributes:
        title: The ``##`` heading.
        markdown: The body (markdown).
        figures: PNGs in the report folder, shown below the body.
    """

    title: str
    markdown: str
    figures: list[Path] = field(default_factory=list)


@dataclass(frozen=True)
class SectionContext:
    """What a section may need besides the runs.

    Attributes:
        uri: The MLflow store the runs were read from.
        experiments: The MLflow experiment names of the report.
        figures: False under ``--no-figures``: write tables only.
    """

    uri: str | None
    experiments: list[str]
    figures: bool = True


def run_sections(runs: pd.DataFrame, out_dir: Path, context: SectionContext
                 ) -> tuple[list[Section], list[str]]:
    """Every registered section's output, and a problem line per section that failed."""
    from hcnm_lab.config.plugins import load_plugins
    from hcnm_lab.core.registry import REPORT_SECTIONS

    load_plugins()
    made: list[Section] = []
    problems: list[str] = []
    for entry in REPORT_SECTIONS:
        try:
            made += list(entry.obj(runs, out_dir, context) or [])
        except Exception as e:  # a plugin's section must not sink the report
            problems.append(f"report section {entry.name!r} ({entry.source}) failed: "
                            f"{type(e).__name__}: {e}")
    return made, problems


def sections_markdown(sections: list[Section], out_dir: Path) -> str:
    """The sections as markdown (figures linked relative to ``out_dir``)."""
    lines: list[str] = []
    for s in sections:
        lines += [f"## {s.title}", "", s.markdown.rstrip(), ""]
        for png in s.figures:
            try:
                rel = Path(png).resolve().relative_to(Path(out_dir).resolve()).as_posix()
            except ValueError:  # outside the report folder: link it as it is
                rel = str(png)
            lines += [f"![{s.title}]({rel})", ""]
    return "\n".join(lines)
