"""Registries: one per kind of thing a config can choose by name.

A config chooses by name (``learner=hcnm`` picks the entry ``hcnm`` of
:data:`LEARNERS`). Duplicate names raise; unknown names raise with the known names and a
close-match hint (the shape of Gymnasium's registry).
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from hcnm_lab.core.errors import UnknownNameError

T = TypeVar("T")


@dataclass(frozen=True)
class Entry(Generic[T]):
    """One registered item.

    Attributes:
        name: The name configs use.
        obj: The factory or class.
        params: Optional dataclass that validates the entry's config block.
        source: Where it came from (``hcnm_lab`` or a plugin's distribution name).
        label: Its display name in tables and figures (``DQN``); empty: ``name``.
    """

    name: str
    obj: T
    params: type | None = None
    source: str = "hcnm_lab"
    doc: str = field(default="", compare=False)
    label: str = ""


class Registry(Generic[T]):
    """A name -> entry map for one kind (scenario, robot, learner, ...)."""

    #: Set by the plugin loader while a plugin imports, so entries record their source.
    current_source: str = "hcnm_lab"

    def __init__(self, kind: str):
        self.kind = kind
        self._entries: dict[str, Entry[T]] = {}

    def register(
        self, name: str, obj: T | None = None, *, params: type | None = None,
        label: str = "",
    ) -> Callable[[T], T] | T:
        """Register ``obj`` under ``name``; usable as a decorator.

        Raises:
            ValueError: ``name`` is already registered.
        """

        def add(target: T) -> T:
            if name in self._entries:
                prev = self._entries[name]
                raise ValueError(
                    f"{self.kind} {name!r} is already registered (by {prev.source}); "
                    "choose another name"
                )
            doc = (getattr(target, "__doc__", None) or "").strip().splitlines()
            self._entries[name] = Entry(
                name, target, params, Registry.current_source, doc[0] if doc else "", label
            )
            return target

        return add if obj is None else add(obj)

    def unregister(self, name: str) -> None:
        """Remove an entry (for tests that register temporary items)."""
        del self._entries[name]

    def get(self, name: str) -> Entry[T]:
        """The entry for ``name``.

        Raises:
            UnknownNameError: With the known names and a close-match hint.
        """
        try:
            return self._entries[name]
        except KeyError:
            raise UnknownNameError(self.unknown_message(name)) from None

    def unknown_message(self, name: str) -> str:
        """The one-line message for an unknown ``name``."""
        known = sorted(self._entries)
        close = difflib.get_close_matches(str(name), known, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        return f"unknown {self.kind} {name!r}{hint}; known: {', '.join(known) or '(none)'}"

    def names(self) -> list[str]:
        """Registered names, sorted."""
        return sorted(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[Entry[T]]:
        return iter(self._entries[n] for n in self.names())


SCENARIOS: Registry[Any] = Registry("scenario kind")
ROBOTS: Registry[Any] = Registry("robot")
LEARNERS: Registry[Any] = Registry("learner")
SUBTASK_RULES: Registry[Any] = Registry("sub-task rule set")
TRACKERS: Registry[Any] = Registry("tracking writer")
#: Extra report sections (:mod:`hcnm_lab.report.report`): each entry is a callable
#: ``section(runs, out_dir, context) -> list[Section]`` called after the report's own
#: content; it returns ``[]`` when none of its runs are among ``runs``.
REPORT_SECTIONS: Registry[Any] = Registry("report section")

ALL: dict[str, Registry[Any]] = {
    "scenario": SCENARIOS,
    "robot": ROBOTS,
    "learner": LEARNERS,
    "subtasks": SUBTASK_RULES,
    "tracking": TRACKERS,
    "report section": REPORT_SECTIONS,
}
