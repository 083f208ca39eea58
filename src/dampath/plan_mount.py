"""Where the mount goes: ``dampath plan``'s search over the mount's place (PLAN.yaml
``mount``), above the search for one mount (:class:`dampath.planning.Planning`).

The plant's mount is an estimate of where the crew sets the anchor; a plant may leave the
arm too little room there (docs/plants.md, The mount). Each move of the mount (dx, dy along
the world's x and y, m; dyaw about the world's z at the base, rad) is searched in full,
nearest the plant's own first, until one plans and verifies or ``mount.tries`` have been
searched. "Nearest" is ``hypot(dx, dy) + LEVER * |dyaw|``: a turn counts as the move of
a point ``LEVER`` from the base, about the arm's reach to the manway. Ties keep the order
of the lists. The answer is the planned mount's, else that of the mount whose search got
furthest (:func:`dampath.planning.furthest`); ``Outcome.mounts`` lists every mount
searched, with its answer.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from pathlib import Path

from dampath.job import Progress
from dampath.plan import MountConfig, PlanConfig, move_record, move_words
from dampath.planning import Outcome, Planning, furthest

#: m: the lever that makes a yaw of the base (rad) a distance, to order the moves.
LEVER = 0.5


def moves(mount: MountConfig) -> list[tuple[float, float, float]]:
    """Every (dx, dy, dyaw) of ``mount``'s lists, nearest the plant's mount first."""
    grid = list(itertools.product(mount.x, mount.y, mount.yaw))
    return sorted(grid, key=lambda m: math.hypot(m[0], m[1]) + LEVER * abs(m[2]))


def row(move: tuple[float, float, float], outcome: Outcome) -> dict:
    """plan.json's line for one mount searched."""
    answer = "planned" if outcome.ok else "budget spent" if outcome.budget_spent else "infeasible"
    return {
        **move_record(move),
        "answer": answer,
        "candidates": len(outcome.candidates),
        "time_s": round(sum(outcome.phases.values()), 1),
        "blocked": None if outcome.ok else outcome.blocked,
    }


def nearest(
    config: PlanConfig,
    source: Path,
    note: Callable[[str], None] = lambda text: None,
    progress: Progress | None = None,
) -> Planning:
    """The plan at the nearest mount of ``config.mount``: made (its inputs checked)
    before any search, then given to :func:`place`."""
    return Planning(config, source, note, progress, moves(config.mount)[0])


def place(first: Planning) -> tuple[Planning, Outcome]:
    """Search ``first``'s plan (:func:`nearest`) at each mount of its ``mount``: the
    planning and outcome of the mount that planned, else of the one that got furthest,
    its ``mounts`` every mount searched and its ``phases`` the sum over them (s)."""
    config: PlanConfig = first.config
    tried: list[tuple[Planning, Outcome]] = []
    todo = moves(config.mount)[: config.mount.tries]
    assert tuple(todo[0]) == first.move, "the first planning is the nearest mount's"
    for k, move in enumerate(todo):
        if k:
            first.note(f"mount {k + 1} of {len(todo)}: {move_words(move)}")
        planning = first if k == 0 else _again(first, move)
        outcome = planning.run()
        tried.append((planning, outcome))
        if outcome.ok:
            break
    planning, outcome = tried[-1]
    if not outcome.ok and len(tried) > 1:
        blocked = [o.blocked for _, o in tried if o.blocked is not None]
        worst = furthest(blocked, planning.order)
        planning, outcome = next((p, o) for p, o in tried if o.blocked is worst)
    if len(todo) > 1:
        outcome.mounts = [row(p.move, o) for p, o in tried]
        outcome.phases = {
            name: sum(o.phases.get(name, 0.0) for _, o in tried) for name in outcome.phases
        }
    return planning, outcome


def _again(first: Planning, move: tuple[float, float, float]) -> Planning:
    """``first``'s plan, at the mount moved by ``move``."""
    return Planning(first.config, Path(first.source), first.note, first.progress, move)
