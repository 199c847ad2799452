"""The hierarchy of CNM nodes (Fig. 1, Sec. 3.1) built from a behaviour table.

``hierarchical``: one Level-1 node per sub-task over its coarse behaviours, and a lower
node under every refined behaviour (Table I). ``single``: the single-structure model of
Sec. 4.2.2, one node over every distinct leaf behaviour, on the union state space.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hcnm_lab.learning.behaviours import Behaviour
from hcnm_lab.sensing.states import ALL, DYNAMIC, SUBTASKS, StateSpace


@dataclass
class Node:
    """One CNM: a choice among ``names`` conditioned on ``n_cond`` states.

    Attributes:
        id: Index in :attr:`Hierarchy.nodes`.
        branch: The sub-task branch it belongs to.
        level: 1 for the sub-task layer, 2+ for refinements.
        names: Its children's behaviour names.
        child_nodes: For each child, the node that refines it, or None for a leaf.
        leaves: For each leaf child, its behaviour.
        conditioned: True when it is conditioned on the discrete state.
        n_cond: Number of conditioning states (1 when conditioned on the parent only).
    """

    id: int
    branch: int
    level: int
    names: list[str]
    child_nodes: list[int | None]
    leaves: list[Behaviour | None]
    conditioned: bool
    n_cond: int
    parent: tuple[int, int] | None = None


@dataclass
class Branch:
    """A sub-task's part of the hierarchy (or the whole single-structure model)."""

    name: str
    space: str
    n_states: int
    error_kind: int
    root: int


@dataclass
class Hierarchy:
    """All nodes and branches; :meth:`paths` enumerates behaviour paths (Def. 1)."""

    structure: str
    branches: list[Branch]
    nodes: list[Node] = field(default_factory=list)

    def paths(self, branch: int) -> list[tuple[str, list[tuple[int, int]]]]:
        """Every behaviour path of ``branch`` as (``a1/a11x`` name, [(node, child)])."""
        out: list[tuple[str, list[tuple[int, int]]]] = []

        def walk(node_id: int, prefix: list[tuple[int, int]], names: list[str]) -> None:
            node = self.nodes[node_id]
            for k, name in enumerate(node.names):
                steps = [*prefix, (node_id, k)]
                sub = node.child_nodes[k]
                if sub is None:
                    out.append(("/".join([*names, name]), steps))
                else:
                    walk(sub, steps, [*names, name])

        walk(self.branches[branch].root, [], [])
        return out

    def signature(self) -> list[list[str]]:
        """Node names, to check that a saved state fits this hierarchy."""
        return [[str(n.branch), str(n.level), *n.names] for n in self.nodes]


def build_hierarchy(tables: dict[str, list[Behaviour]], space: StateSpace, structure: str,
                    condition_on_state: bool, single_error: str = "all") -> Hierarchy:
    """The node hierarchy for behaviour ``tables`` (one list per sub-task name).

    ``single_error`` is the single structure's error: ``all`` (every sub-task's terms,
    the error its union state implies; docs/model.md §5) or ``dynamic`` (the dynamic-avoidance
    error alone, which says nothing of static obstacles: the earlier reading).
    """
    if structure == "single":
        seen: dict[tuple, Behaviour] = {}
        for name in SUBTASKS:
            for _, leaf in (x for b in tables[name] for x in b.leaves()):
                seen.setdefault(leaf.signature(), leaf)
        leaves = list(seen.values())
        kind = {"all": ALL, "dynamic": DYNAMIC}[single_error]
        h = Hierarchy("single", [Branch("all", "all", space.size("all"), kind, 0)])
        h.nodes.append(Node(0, 0, 1, [b.name for b in leaves], [None] * len(leaves), leaves,
                            True, space.size("all")))
        return h
    if structure != "hierarchical":
        raise ValueError(f"structure must be 'hierarchical' or 'single'; got {structure!r}")
    h = Hierarchy("hierarchical", [])
    for bi, name in enumerate(SUBTASKS):
        n_states = space.size(name)
        h.branches.append(Branch(name, name, n_states, bi, len(h.nodes)))
        _add(h, bi, 1, tables[name], n_states, condition_on_state, None)
    return h


def _add(h: Hierarchy, branch: int, level: int, items: list[Behaviour], n_states: int,
         cond: bool, parent: tuple[int, int] | None) -> int:
    conditioned = level == 1 or cond
    node = Node(len(h.nodes), branch, level, [b.name for b in items], [None] * len(items),
                [b if b.is_leaf else None for b in items], conditioned,
                n_states if conditioned else 1, parent)
    h.nodes.append(node)
    for k, b in enumerate(items):
        if not b.is_leaf:
            node.child_nodes[k] = _add(h, branch, level + 1, b.children, n_states, cond,
                                       (node.id, k))
    return node.id
