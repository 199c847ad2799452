"""Values a process computes once per key. A sweep worker builds job after job from the
same few config blocks and scenes (the jobs differ in a seed or a group choice), so what
depends only on that content is kept, per process, and reused.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

T = TypeVar("T")

#: Entries a table keeps at most; a full table starts over.
MAX_ENTRIES = 256


def remembered(table: dict[Hashable, T], key: Hashable, make: Callable[[], T]) -> T:
    """``table[key]``, made by ``make()`` the first time. A ``make`` that raises keeps
    nothing, so the same key raises again."""
    if key not in table:
        value = make()
        if len(table) >= MAX_ENTRIES:
            table.clear()
        table[key] = value
    return table[key]


def content_key(block: Any) -> str:
    """A key for a config dataclass by its content (every field, nested ones too)."""
    return repr(dataclasses.asdict(block))
