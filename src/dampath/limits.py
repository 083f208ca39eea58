"""Limits: objects that build inequality rows ``G qdot <= h`` of a tick, each row named.

A position constraint is written as in the paper, ``R_i(q) <= 0``, and held on the
*predicted* next pose with a gain gamma in (0, 1]:

    R_i(q) + dt grad R_i^T qdot <= (1 - gamma) R_i(q)
    <=>  grad R_i^T qdot <= -gamma R_i(q) / dt            (row g_i = grad R_i, h_i)

so rows are in velocity units (rad/s, m/s) and a tick closes at most the fraction gamma of
the gap to a boundary (:meth:`Rows.position`).

The :class:`Limit` protocol: ``names``, the rows a limit can give, and ``rows(state, dt)``,
the rows of one tick, whose ``ids`` are indices into ``names`` (from 0). The solver turns
them into the tick's ids (``docs/qp.md``): the joint limits of eq. (16) are ids 1..2n, then
velocity limits, then the user's limits in the order given, then the distance rows. The
built-ins: :class:`JointLimits`, :class:`VelocityLimits` and :class:`DistanceLimits`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from dampath import kernels
from dampath.errors import InputError
from dampath.robots.robot import Robot
from dampath.state import TickState


@dataclass(slots=True)  # not frozen: a frozen one costs ~1 us more per tick to build
class Rows:
    """Rows ``G qdot <= h``: ``ids`` (k,), ``names`` (k,), ``G`` (k, n), ``h`` (k,).

    ``value`` (k,) is R_i(q) (m or rad, <= 0 inside) and ``gain`` (k,) its gamma, for rows
    of the predicted-pose form; a row that bounds a velocity directly has value 0 and gain
    0. ``family`` (k,) names the physical constraint a row belongs to (the two limits of a
    joint, the contacts of one monitored pair): the working-set method exchanges within it.
    """

    ids: np.ndarray
    names: tuple[str, ...]
    G: np.ndarray
    h: np.ndarray
    value: np.ndarray
    gain: np.ndarray
    family: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.names)

    @staticmethod
    def empty(n: int) -> Rows:
        """No rows, for ``n`` joints."""
        none = np.zeros(0)
        return Rows(np.zeros(0, dtype=int), (), np.zeros((0, n)), none, none, none, ())

    @staticmethod
    def position(
        names: Sequence[str],
        value: object,
        gradient: object,
        gain: float,
        dt: float,
        ids: object = None,
        family: Sequence[str] | None = None,
    ) -> Rows:
        """Predicted-pose rows ``gradient qdot <= -gain value / dt`` from R_i (k,) and
        grad R_i (k, n); ``ids`` default to 0..k-1, ``family`` to the names."""
        value = np.asarray(value, dtype=float).reshape(-1)
        gradient = np.asarray(gradient, dtype=float)
        if gradient.ndim == 1:  # one row
            gradient = gradient[None, :]
        k = value.size
        return Rows(
            np.arange(k) if ids is None else np.asarray(ids, dtype=int),
            tuple(names),
            gradient,
            (-gain / dt) * value,
            value,
            np.full(k, float(gain)),
            tuple(names) if family is None else tuple(family),
        )

    @staticmethod
    def stack(parts: Sequence[Rows], n: int, first_ids: Sequence[int] | None = None) -> Rows:
        """All rows of ``parts``, in order, part k's ids shifted by ``first_ids[k]`` (none
        by default)."""
        shifts = [0] * len(parts) if first_ids is None else first_ids
        kept = [(p, f) for p, f in zip(parts, shifts, strict=True) if p.h.size]
        if not kept:
            return Rows.empty(n)
        if len(kept) == 1:
            p, first = kept[0]
            return Rows(p.ids + first, p.names, p.G, p.h, p.value, p.gain, p.family)
        ids, G, h, value, gain = kernels.stack_rows([p for p, _ in kept], [f for _, f in kept])
        names, family = kept[0][0].names, kept[0][0].family
        for p, _ in kept[1:]:  # a few blocks: + is several times faster than sum()
            names, family = names + p.names, family + p.family
        return Rows(ids, names, G, h, value, gain, family)

    def index(self, name: str) -> int:
        """Position of the row called ``name``, or InputError."""
        try:
            return self.names.index(name)
        except ValueError:
            raise InputError(f"no row {name!r} at this tick; rows: {self.names}") from None


@runtime_checkable
class Limit(Protocol):
    """Builds a tick's inequality rows. ``names``: every row it can give, in id order;
    ``rows(state, dt)``: the rows at the state's q for a period ``dt`` (s), ``ids`` indexing
    ``names``. Only the last limit of a solver (the distance rows) may give ids past
    ``len(names)``."""

    names: tuple[str, ...]

    def rows(self, state: TickState, dt: float) -> Rows: ...


def _number_order(robot: Robot) -> np.ndarray:
    """Configuration indices sorted by the paper's joint number."""
    return np.argsort(robot.joint_numbers)


class JointLimits:
    """Eq. (16) for every joint: local ids ``2i-2`` (lower) and ``2i-1`` (upper) for joint
    number i (the solver's ids 2i-1 and 2i), names ``joint4/min`` and ``joint4/max``.

    A joint past a limit (R_i > 0) must move back at least at min(gamma R_i / dt,
    ``recovery_speed`` v), v its velocity limit (``velocity`` (n,), default the robot's):
    the row's h is max(-gamma R_i / dt, -``recovery_speed`` v), never below the floor, since
    gamma R_i / dt alone could ask for more than v (the recovery of ``docs/qp.md``). It may
    move back faster, up to v (the velocity rows). With a ``margin`` (n,) (rad or m, >= 0,
    configuration order) the rows stand that far inside the limits."""

    def __init__(
        self,
        robot: Robot,
        gain: float,
        velocity: np.ndarray | None = None,
        recovery_speed: float = 0.5,
        margin: np.ndarray | None = None,
    ) -> None:
        order = _number_order(robot)
        n = robot.n
        self.index = np.repeat(order, 2)  # configuration index of each row, in id order
        self.sign = np.tile([-1.0, 1.0], n)  # R = lo - q (grad -1), R = q - hi (grad +1)
        inside = np.zeros(n) if margin is None else np.asarray(margin, dtype=float)
        lower, upper = robot.limits.lower + inside, robot.limits.upper - inside
        self.bound = np.ravel(np.column_stack([lower, upper])[order])
        speed = robot.velocity_limits if velocity is None else np.asarray(velocity, dtype=float)
        self.floor = -recovery_speed * speed[self.index]  # the fastest return asked (h >= it)
        self._none = np.full(2 * n, -np.inf)
        joints = [robot.joint_names[k] for k in order]
        self.names = tuple(f"{j}/{side}" for j in joints for side in ("min", "max"))
        G = np.zeros((2 * n, n))
        G[np.arange(2 * n), self.index] = self.sign
        self._template = Rows.position(
            self.names, np.zeros(2 * n), G, gain, 1.0, family=[j for j in joints for _ in range(2)]
        )
        self.gain = gain

    def values(self, q: np.ndarray) -> np.ndarray:
        """R_i(q) in id order (rad or m; <= 0 inside the limits)."""
        return kernels.bound_rows(q, self.index, self.sign, self.bound, 0.0, self._none)[1]

    def rows(self, state: TickState, dt: float) -> Rows:
        t = self._template
        h, value = kernels.bound_rows(
            state.q, self.index, self.sign, self.bound, -self.gain / dt, self.floor
        )
        return Rows(t.ids, t.names, t.G, h, value, t.gain, t.family)


class VelocityLimits:
    """``|qdot| <= v`` per joint (rad/s or m/s, configuration order), two rows per joint
    in joint-number order, names ``joint4/-v`` and ``joint4/+v``. Every solver holds
    them (the robot's ``velocity_limits``, or lower ones of the configuration)."""

    def __init__(self, robot: Robot, velocity: np.ndarray) -> None:
        order = _number_order(robot)
        n = robot.n
        joints = [robot.joint_names[k] for k in order]
        self.names = tuple(f"{j}/{s}" for j in joints for s in ("-v", "+v"))
        G = np.zeros((2 * n, n))
        G[np.arange(2 * n), np.repeat(order, 2)] = np.tile([-1.0, 1.0], n)
        h = np.repeat(np.asarray(velocity, dtype=float)[order], 2)
        family = tuple(f"{j}/velocity" for j in joints for _ in range(2))
        zeros = np.zeros(2 * n)
        self._rows = Rows(np.arange(2 * n), self.names, G, h, zeros, zeros, family)

    def rows(self, state: TickState, dt: float) -> Rows:
        return self._rows


class DistanceLimits:
    """Velocity dampers ``R = d_s - d <= 0`` for every contact of the state's distance
    report: ``safety`` d_s (m), ``gain`` gamma. A contact inside d_s is asked away at most
    ``recovery_speed`` times the fastest the joints' ``velocity`` limits (n,) could take
    it, so that one damper alone can always be met.

    Monitored pair p (of P) names the row of its nearest solid after itself
    (``link3/bowl``, local id p) and that of its r-th nearest contact within the seam band
    ``link3/bowl~r`` (r >= 2, local id p + (r - 1) P): ids follow the monitored pair and the
    rank, whatever the tiling of its part. All rows of a pair are one family.
    """

    def __init__(
        self,
        pair_names: tuple[str, ...],
        safety: float,
        gain: float,
        velocity: np.ndarray,
        recovery_speed: float = 0.5,
    ) -> None:
        self.names = pair_names
        self.safety = safety
        self.gain = gain
        self.velocity = np.array(velocity, dtype=float)
        self.recovery_speed = recovery_speed
        self._row_names = list(pair_names)  # by local id; grown a rank at a time
        self._last: tuple[bytes, tuple[str, ...], tuple[str, ...]] = (b"", (), ())

    def row_name(self, local: int) -> str:
        """The name of local id ``local``: ``link3/bowl``, ``link3/bowl~2``..."""
        while local >= len(self._row_names):
            rank = len(self._row_names) // len(self.names) + 1
            self._row_names += [f"{name}~{rank}" for name in self.names]
        return self._row_names[local]

    def rows(self, state: TickState, dt: float) -> Rows:
        report = state.distances
        if report is None:
            raise InputError("DistanceLimits needs a state with a distance engine")
        if not report.contact_pair.size:
            return Rows.empty(state.robot.n)
        local, G, h, value, gains = kernels.distance_rows(
            report.contact_group,
            report.contact_rank,
            report.contact_distance,
            report.rows,
            len(self.names),
            self.safety,
            self.gain,
            dt,
            self.velocity,
            self.recovery_speed,
        )
        names, family = self._labels(local)
        return Rows(local, names, G, h, value, gains, family)

    def _labels(self, local: np.ndarray) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """The names and families of the rows of local ids ``local`` (sorted); those of the
        last call again when the ids are the same (the contacts change seldom)."""
        key = local.tobytes()
        if key != self._last[0]:
            self.row_name(int(local[-1]))  # the names up to the largest id
            table, pair_names = self._row_names, self.names
            names = tuple([table[k] for k in local.tolist()])
            groups = (local % len(pair_names)).tolist()
            self._last = (key, names, tuple([pair_names[g] for g in groups]))
        return self._last[1], self._last[2]
