"""Behaviours as data (Eq. 26, Table I): a tree of any depth per sub-task.

Each behaviour has ``turn_deg`` (positive counter-clockwise; the paper's "+" is
clockwise, so its "+20 deg" is ``turn_deg: -20``) and ``advance_mm``, or
``stand_still: true``. A behaviour with ``children`` is refined by a lower-level CNM; one
without is a leaf and executes itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from hcnm_lab.core.errors import ConfigError
from hcnm_lab.engine.robots import Command

BEHAVIOUR_KEYS = {"name", "turn_deg", "advance_mm", "stand_still", "children"}


@dataclass
class Behaviour:
    """A node of the behaviour tree.

    Attributes:
        name: Unique within its sub-task (e.g. ``a1``, ``a111``).
        turn_deg: Turn in place, degrees counter-clockwise.
        advance_mm: Advance after the turn, millimetres.
        stand_still: Wait ``stand_still_s`` instead of moving.
        children: Refinements (empty for a leaf).
    """

    name: str
    turn_deg: float = 0.0
    advance_mm: float = 0.0
    stand_still: bool = False
    children: list[Behaviour] = field(default_factory=list)
    _commands: dict[int, Command] = field(default_factory=dict, init=False, repr=False,
                                          compare=False)

    @property
    def is_leaf(self) -> bool:
        """True when nothing refines this behaviour."""
        return not self.children

    def command(self, stand_still_ticks: int) -> Command:
        """This behaviour as engine motion (made once per stand-still length: a Command
        is immutable)."""
        cmd = self._commands.get(stand_still_ticks)
        if cmd is None:
            cmd = (Command(0.0, 0.0, stand_still_ticks) if self.stand_still
                   else Command(math.radians(self.turn_deg), self.advance_mm / 1000.0, 0))
            self._commands[stand_still_ticks] = cmd
        return cmd

    def signature(self) -> tuple[float, float, bool]:
        """What the behaviour does, to find duplicates across sub-tasks."""
        return (round(self.turn_deg, 9), round(self.advance_mm, 9), self.stand_still)

    def leaves(self, prefix: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], Behaviour]]:
        """(path of names, leaf) for every leaf below and including this node."""
        here = (*prefix, self.name)
        if self.is_leaf:
            return [(here, self)]
        return [x for c in self.children for x in c.leaves(here)]


def parse_behaviours(items: Any, key: str) -> list[Behaviour]:
    """Behaviour list from config data.

    Raises:
        ConfigError: Naming the key (e.g. ``behaviours.subtasks.static[0].turn_deg``).
    """
    if not isinstance(items, list | tuple) or not items:
        raise ConfigError(key, "must be a non-empty list of behaviours")
    out = []
    for i, it in enumerate(items):
        k = f"{key}[{i}]"
        b = _behaviour(it, k)
        if it.get("children"):  # one frame per level: a deep tree recurses only here
            b.children = parse_behaviours(_listed(it["children"], f"{k}.children"),
                                          f"{k}.children")
        out.append(b)
    names = [b.name for b in out]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ConfigError(key, f"duplicate behaviour name {sorted(dup)[0]!r}")
    return out


def _listed(children: Any, k: str) -> list[Any]:
    """``children`` as a list (a config's list is not one), or a one-line error: a
    number, text or mapping is not a list of behaviours."""
    if isinstance(children, str) or hasattr(children, "keys") \
            or not hasattr(children, "__iter__"):
        raise ConfigError(k, "must be a non-empty list of behaviours")
    return list(children)


def _behaviour(it: Any, k: str) -> Behaviour:
    """The behaviour the config data at ``k`` describes, without its children (a leaf
    must turn, advance or stand still)."""
    _check_behaviour(it, k)
    b = Behaviour(str(it["name"]), float(it.get("turn_deg", 0.0)),
                  float(it.get("advance_mm", 0.0)), bool(it.get("stand_still", False)))
    if not b.stand_still and b.turn_deg == 0 and b.advance_mm == 0 and not it.get("children"):
        raise ConfigError(k, "a leaf must turn, advance or stand_still")
    return b


def _check_behaviour(it: Any, k: str) -> None:
    """Raise unless ``it`` is a mapping of known keys with a name, and numbers for
    ``turn_deg`` and ``advance_mm`` (this one >= 0)."""
    if not isinstance(it, dict):
        raise ConfigError(k, "must be a mapping with name, turn_deg, advance_mm")
    unknown = set(it) - BEHAVIOUR_KEYS
    if unknown:
        raise ConfigError(f"{k}.{sorted(unknown)[0]}",
                          f"unknown key; known: {', '.join(sorted(BEHAVIOUR_KEYS))}")
    if "name" not in it:
        raise ConfigError(k, "needs a name")
    for num in ("turn_deg", "advance_mm"):
        v = it.get(num, 0.0)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ConfigError(f"{k}.{num}", f"must be a number; got {v!r}")
    if it.get("advance_mm", 0.0) < 0:
        raise ConfigError(f"{k}.advance_mm", "must be >= 0")
