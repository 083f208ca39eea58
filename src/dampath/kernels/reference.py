"""The tick's numeric kernels in numpy: the reference that the native kernels
(:mod:`dampath.kernels._native`) are tested against, and the fallback where those are not
built. Same signatures, same results (to rounding). Its size: the twin of every native
kernel, in one file as the native ones are."""

from __future__ import annotations

import struct

import numpy as np
import pinocchio as pin

SQRT2 = float(np.sqrt(2.0))
#: DAQP's "no lower bound" of an inequality row.
NO_LOWER_BOUND = -1e30


def point_rows(
    J: np.ndarray,
    support: np.ndarray,
    joints: np.ndarray,
    points: np.ndarray,
    directions: np.ndarray,
) -> np.ndarray:
    """``d^T J(p)`` (k, n): ``d^T J_v + (p x d)^T J_w`` masked to each joint's support."""
    d = np.asarray(directions, dtype=float)
    rows = d @ J[:3] + np.cross(points, d) @ J[3:]
    return rows * support[joints]


def pair_rows(
    J: np.ndarray,
    support: np.ndarray,
    body_joint: np.ndarray,
    other_joint: np.ndarray,
    pairs: np.ndarray,
    body_points: np.ndarray,
    other_points: np.ndarray,
    directions: np.ndarray,
) -> np.ndarray:
    """``d^T (J_other(p_other) - J_body(p_body))`` (k, n) of k pairs (indices ``pairs`` into
    the joint tables ``body_joint`` and ``other_joint``): :func:`point_rows` of the other
    side minus that of the body (a side on joint 0, the world, has no support: zero)."""
    body, other = body_joint[pairs], other_joint[pairs]
    return point_rows(J, support, other, other_points, directions) - point_rows(
        J, support, body, body_points, directions
    )


def joint_axis_derivatives(J: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """dJ/dq (6, n, n), indexed ``[row, i, k]``, of the masked spatial Jacobian J (6, n;
    [v; omega], world frame) of a chain of 1-dof joints in Pinocchio's order (a joint's
    ancestors before it): ``dS_i/dq_k = S_k x S_i`` (the motion cross product ``(w_k x v_i +
    v_k x w_i, w_k x w_i)``) for masked k < i, else 0. These are Pinocchio's kinematic
    Hessians (``tests/test_objective.py``)."""
    v, w = J[:3].T, J[3:].T  # (n, 3)
    linear = np.cross(w[:, None], v[None, :]) + np.cross(v[:, None], w[None, :])  # [k, i]
    angular = np.cross(w[:, None], w[None, :])
    chain = np.triu(np.outer(mask, mask), k=1)[:, :, None]  # k < i, both on the chain
    bracket = np.concatenate([linear, angular], axis=2) * chain  # (k, i, 6)
    return bracket.transpose(2, 1, 0)


def manipulability(
    J: np.ndarray, mask: np.ndarray, weight: float, eps: float
) -> tuple[float, np.ndarray]:
    """``weight / sqrt(det(A))``, A = jac jac^T + eps I, jac = J masked (the dofs ``mask``
    (n,; 1 or 0) that move the tool's joint), and its gradient ``-H sum (A^-1 jac) *
    dJ/dq`` with dJ/dq from :func:`joint_axis_derivatives`."""
    jac = J * mask
    gram = jac @ jac.T + eps * np.eye(6)
    value = weight / np.sqrt(float(np.linalg.det(gram)))
    tensor = joint_axis_derivatives(J, mask)
    return value, -value * np.einsum("ri,rik->k", np.linalg.solve(gram, jac), tensor)


def potential(
    poses: np.ndarray,
    joints: np.ndarray,
    local: np.ndarray,
    J: np.ndarray,
    support: np.ndarray,
    count: int,
    weight: float,
) -> tuple[float, np.ndarray]:
    """``weight * sum 1 / |P_j - P_d|^2`` over the first ``count`` points (homogeneous
    ``local`` (2 count, 4) in the frames of ``joints``), the payload's centre the last
    ``count`` ones; and its gradient."""
    points = np.einsum("kij,kj->ki", poses[joints], local)[:, :3]
    r = points[:count] - points[count:]
    r2 = np.einsum("ki,ki->k", r, r)
    rows = point_rows(J, support, joints, points, np.vstack([r, -r]))
    scale = (-2.0 * weight) / r2**2
    return float(np.sum(weight / r2)), scale @ (rows[:count] + rows[count:])


def displacement(
    rotations: np.ndarray,
    translations: np.ndarray,
    body: np.ndarray,
    group: np.ndarray,
    rotation_ref: np.ndarray,
    translation_ref: np.ndarray,
    extent: np.ndarray,
    groups: int,
) -> np.ndarray:
    """Per group, the sum over its sides s of ``|t - t_ref| + extent |R - R_ref|_F / sqrt 2``
    (body ``body[s]`` now against its pose at the group's last look)."""
    gap = _moved(rotations[body], translations[body], rotation_ref, translation_ref, extent)
    return np.bincount(group, weights=gap, minlength=groups)


def _moved(
    rotations: np.ndarray,
    translations: np.ndarray,
    rotation_ref: np.ndarray,
    translation_ref: np.ndarray,
    extent: np.ndarray,
) -> np.ndarray:
    """``|t - t_ref| + extent |R - R_ref|_F / sqrt 2`` row by row (k,): how far any point
    within ``extent`` of a body's origin has moved between two poses (k, 3, 3) and (k, 3)."""
    dt, dr = translations - translation_ref, rotations - rotation_ref
    gap = np.sqrt(np.einsum("si,si->s", dt, dt))
    return gap + extent * np.sqrt(np.einsum("sij,sij->s", dr, dr)) / SQRT2


def group_minima(group: np.ndarray, values: np.ndarray, groups: int) -> np.ndarray:
    """Per group (of ``groups``), the smallest of its ``values`` (+inf for a group with
    none)."""
    d_min = np.full(groups, np.inf)
    np.minimum.at(d_min, group, values)
    return d_min


def finite(c: np.ndarray, G: np.ndarray, h: np.ndarray) -> bool:
    """Whether a problem's gradient ``c`` (n,), rows ``G`` (k, n) and ``h`` (k,) are all
    finite."""
    return bounded(c, np.inf) and bounded(h, np.inf) and bool(np.isfinite(G).all())


def distance_rows(
    group: np.ndarray,
    rank: np.ndarray,
    distance: np.ndarray,
    rows: np.ndarray,
    pairs: int,
    safety: float,
    gain: float,
    dt: float,
    velocity: np.ndarray,
    recovery: float,
) -> tuple[np.ndarray, ...]:
    """The velocity dampers of k contacts (monitored pair ``group``, ``rank`` in it, at
    ``distance`` with dd/dq ``rows`` (k, n)) in the order of their local ids ``group +
    pairs (rank - 1)`` (stable): the ids, G = -dd/dq, h = -gain R / dt, R = safety -
    distance (m) and the gains. A contact inside the safety distance is asked away at most
    ``recovery`` times the fastest the joints' ``velocity`` limits (n,) could take it:
    ``h >= -recovery * |G| v``."""
    if velocity.shape != (rows.shape[1],):
        raise ValueError("distance_rows: one velocity limit per column of the rows")
    local = group + pairs * (rank - 1)
    order = np.argsort(local, kind="stable")
    value = safety - distance[order]
    G = -rows[order]
    h = np.maximum((-gain / dt) * value, -recovery * (np.abs(G) @ velocity))
    return local[order], G, h, value, np.full(value.size, gain)


def above(x: np.ndarray, threshold: float) -> np.ndarray:
    """The indices (increasing) of the entries of ``x`` (1-D) greater than ``threshold``."""
    return np.flatnonzero(x > threshold)


def residual_norm(A: np.ndarray, x: np.ndarray, b: np.ndarray) -> float:
    """``|A x - b|`` (2-norm) for A (m, n), x (n,), b (m,)."""
    residual = A @ x - b
    return float(np.sqrt(residual @ residual))


def frame_jacobian(J: np.ndarray, support: np.ndarray, point: np.ndarray) -> np.ndarray:
    """The 6 x n Jacobian, world-aligned at ``point`` (3,; world, m), rows [linear;
    angular], of a frame on the body that the dofs ``support`` (n,; 1 or 0) move, from the
    spatial Jacobian ``J`` (6, n): ``v_p = v_O + omega x p``."""
    angular = J[3:] * support
    linear = J[:3] * support + np.cross(angular.T, point).T
    return np.vstack([linear, angular])


def stack_rows(parts: list, shifts: list) -> tuple[np.ndarray, ...]:
    """Of row blocks ``parts`` (objects with ``ids`` (k_i,), ``G`` (k_i, n), ``h``, ``value``
    and ``gain`` (k_i,)): their ids, each block's shifted by its ``shifts`` entry, G, h,
    value and gain, stacked in order."""
    return (
        np.concatenate([p.ids + shift for p, shift in zip(parts, shifts, strict=True)]),
        np.concatenate([p.G for p in parts]),
        np.concatenate([p.h for p in parts]),
        np.concatenate([p.value for p in parts]),
        np.concatenate([p.gain for p in parts]),
    )


def log3(R: np.ndarray) -> np.ndarray:
    """The rotation vector (3,; rad) of a rotation matrix R (3, 3): Pinocchio's ``log3``."""
    return np.asarray(pin.log3(np.asarray(R, dtype=float)), dtype=float)


def pose_error(pose: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``[p_d - p; log3(R_d R^T)]`` (6,; m, rad), world frame, of two 4x4 poses."""
    return np.concatenate([target[:3, 3] - pose[:3, 3], log3(target[:3, :3] @ pose[:3, :3].T)])


def pose_task(
    poses: np.ndarray,
    joint: int,
    placement: np.ndarray,
    J: np.ndarray,
    support: np.ndarray,
    xdot: np.ndarray,
    gain: float,
    target: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """The task rows of a frame at ``placement`` (4, 4) on ``joint``, whose pose is
    ``poses[joint]`` (4, 4; world): its Jacobian (6, n), world-aligned at its origin
    (:func:`frame_jacobian`, ``support[joint]`` its dofs), and ``b = xdot + gain * e`` (6,),
    ``e = pose_error(pose, target)``, or ``xdot`` without a target; and the norms of e's
    position (m) and orientation (rad) parts (0 without a target)."""
    pose = poses[joint] @ placement
    jac = frame_jacobian(J, support[joint], pose[:3, 3])
    if target is None:
        return jac, np.array(xdot, dtype=float), 0.0, 0.0
    error = pose_error(pose, target)
    position, orientation = np.linalg.norm(error[:3]), np.linalg.norm(error[3:])
    return jac, xdot + gain * error, float(position), float(orientation)


def homogeneous(rotations: list, translations: list) -> np.ndarray:
    """The 4x4 poses (k, 4, 4) of k rotations (3, 3) and translations (3,), any layout."""
    poses = np.zeros((len(rotations), 4, 4))
    poses[:, 3, 3] = 1.0
    if rotations:
        poses[:, :3, :3] = np.array(rotations)
        poses[:, :3, 3] = np.array(translations)
    return poses


def equality(
    M: np.ndarray,
    J: np.ndarray,
    G: np.ndarray,
    c: np.ndarray,
    b: np.ndarray,
    h: np.ndarray,
    grad: np.ndarray,
    min_singular: float,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The KKT system of an equality problem, ``[[M, J_ew^T], [J_ew, 0]] [x; nu] = [-c;
    b; h]`` with ``J_ew = [J; G]`` (m + w rows), solved for two right-hand sides (the
    second ``[-grad; 0]``) with one step of iterative refinement: x (n,), and nu (m + w,
    2) of both. None when J_ew has more rows than columns, or singular values below
    ``min_singular`` times the largest in the metric ``diag(M)^-1/2``."""
    n, k = M.shape[0], J.shape[0] + G.shape[0]
    J_ew = np.concatenate([J, G])
    if k > n:
        return None
    try:
        singular = np.linalg.svd(J_ew / np.sqrt(np.diag(M)), compute_uv=False)
    except np.linalg.LinAlgError:  # no convergence: not finite
        return None
    if not singular[-1] >= min_singular * singular[0]:  # also false for NaN
        return None
    kkt = np.zeros((n + k, n + k))
    kkt[:n, :n], kkt[n:, :n], kkt[:n, n:] = M, J_ew, J_ew.T
    drive = np.zeros((n + k, 2))
    drive[:n, 0], drive[n:, 0], drive[:n, 1] = -c, np.concatenate([b, h]), -grad
    try:
        inverse = np.linalg.inv(kkt)
    except np.linalg.LinAlgError:
        return None
    solution = inverse @ drive
    solution += inverse @ (drive - kkt @ solution)  # one step of iterative refinement
    return solution[:n, 0], solution[n:]


def violations(G: np.ndarray, h: np.ndarray, x: np.ndarray, skip: np.ndarray) -> np.ndarray:
    """The rows (indices) that ``x`` misses, ``G_i x - h_i > 1e-9 (1 + |h_i|)``, except
    those of ``skip``, by decreasing excess (ties in index order)."""
    excess = G @ x - h
    excess[skip] = -np.inf
    missed = np.flatnonzero(excess > 1e-9 * (1.0 + np.abs(h)))
    return missed[np.argsort(-excess[missed], kind="stable")]


def daqp_solve(
    H: np.ndarray,
    f: np.ndarray,
    A: np.ndarray,
    upper: np.ndarray,
    lower: np.ndarray,
    sense: np.ndarray,
    primal_tol: float,
) -> tuple[np.ndarray, np.ndarray, int]:
    """DAQP on ``min 1/2 x^T H x + f^T x s.t. lower <= A x <= upper`` (rows of ``sense``, as
    :func:`daqp_rows` gives them), every setting DAQP's default but ``primal_tol``: x,
    the multipliers of the rows and DAQP's exit flag (1: solved)."""
    import daqp

    x, _, exitflag, info = daqp.solve(H, f, A, upper, lower, sense, primal_tol=primal_tol)
    return x, info["lam"], int(exitflag)


def bound_rows(
    q: np.ndarray,
    index: np.ndarray,
    sign: np.ndarray,
    bound: np.ndarray,
    scale: float,
    floor: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Rows of bounds on coordinates of ``q``: R = sign (q[index] - bound) (k,) and h =
    max(scale R, floor) (``scale = -gain / dt``; ``floor`` (k,) the most negative h, the
    speed of a return from beyond a bound)."""
    if not (sign.shape == bound.shape == floor.shape == index.shape):
        raise ValueError("bound_rows: index, sign, bound and floor do not fit")
    value = sign * (q[index] - bound)
    return np.maximum(scale * value, floor), value


def bounded(x: np.ndarray, bound: float) -> bool:
    """Whether every entry of ``x`` (1-D) is finite and at most ``bound`` in magnitude."""
    return bool(np.isfinite(x).all() and np.abs(x).max(initial=0.0) <= bound)


def plain(x: object, n: int, bound: float) -> bool:
    """Whether ``x`` is a numpy array (not a subclass) of ``n`` float64 entries in C order,
    aligned, in native byte order, finite and at most ``bound`` in magnitude: the input a
    tick takes as it is (anything else is checked and copied by the boundary)."""
    return bool(
        type(x) is np.ndarray
        and x.dtype == np.float64
        and x.shape == (n,)
        and x.flags.c_contiguous
        and x.flags.aligned
        and bounded(x, bound)
    )


def inside(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Whether ``lower <= x <= upper`` entry by entry (1-D; NaN is outside)."""
    if not (lower.shape == upper.shape == x.shape):
        raise ValueError("inside: x, lower and upper do not fit")
    return bool(np.all((lower <= x) & (x <= upper)))


def daqp_rows(
    G: np.ndarray,
    h: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    ids: np.ndarray,
    previous: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """DAQP's rows for ``G x <= h, A x = b``: ``[G; A]``, upper ``[h; b]``, lower ``[-1e30;
    b]`` (no lower bound on G's rows) and sense: 0 an inequality, 1 one whose id (``ids``
    (k,)) is in ``previous`` (sorted; DAQP's initial working set), 5 an equality."""
    k = h.size
    sense = np.zeros(k + b.size, dtype=np.intc)
    sense[:k] = np.isin(ids, previous)
    sense[k:] = 5
    lower = np.concatenate([np.full(k, NO_LOWER_BOUND), b])
    return np.vstack([G, A]), np.concatenate([h, b]), lower, sense


def pair_distances(
    d_min: np.ndarray,
    lower: np.ndarray,
    delta: np.ndarray,
    has_pairs: np.ndarray,
    reach: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Each monitored pair's distance and whether it is exact: its minimum ``d_min`` where
    measured (finite), else its bound ``lower - delta``; ``reach`` for a pair with no
    collision pair at all (never exact)."""
    exact = np.isfinite(d_min) & has_pairs
    distance = np.where(exact, d_min, lower - delta)
    distance[~has_pairs] = reach[~has_pairs]
    return distance, exact


def contacts(
    group: np.ndarray, values: np.ndarray, d_min: np.ndarray, detection: float, band: float
) -> tuple[np.ndarray, np.ndarray]:
    """The entries (indices) closer than ``detection`` and within ``band`` of their group's
    minimum ``d_min[group]``, and each one's rank among them in its group."""
    chosen = np.flatnonzero((values < detection) & (values <= d_min[group] + band))
    return chosen, ranks(group[chosen], values[chosen])


def summary(
    measured: np.ndarray,
    values: np.ndarray,
    pair_group: np.ndarray,
    lower: np.ndarray,
    delta: np.ndarray,
    has_pairs: np.ndarray,
    reach: np.ndarray,
    detection: float,
    band: float,
) -> tuple[np.ndarray, ...]:
    """What one measurement gives, in one call: of the collision pairs ``measured`` (at
    ``values``), their monitored pairs ``group`` (``pair_group[measured]``); per monitored
    pair (P = ``lower.size``) its minimum ``d_min`` (:func:`group_minima`), its
    ``distance`` and ``exact`` flag (:func:`pair_distances`); the contacts
    (:func:`contacts`): their collision pairs, distances, monitored pairs and ranks."""
    group = pair_group[measured]
    d_min = group_minima(group, values, lower.size)
    distance, exact = pair_distances(d_min, lower, delta, has_pairs, reach)
    chosen, rank = contacts(group, values, d_min, detection, band)
    return group, d_min, distance, exact, measured[chosen], values[chosen], group[chosen], rank


def body_poses(joints: np.ndarray, body_joint: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World poses (B, 4, 4) of bodies at placements ``local`` (B, 4, 4) on the joints
    ``body_joint`` (B,), from the joints' world poses ``joints`` (njoints, 4, 4)."""
    return joints[body_joint] @ local


def ranks(group: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Each entry's rank in its group, 1 for the smallest (ties: the earlier entry first)."""
    order = np.lexsort((np.arange(values.size), values, group))
    first = np.ones(order.size, dtype=bool)
    first[1:] = group[order][1:] != group[order][:-1]
    positions = np.arange(order.size)
    out = np.empty(order.size, dtype=np.int64)
    out[order] = positions - np.maximum.accumulate(np.where(first, positions, 0)) + 1
    return out


def due(
    delta: np.ndarray,
    near: np.ndarray,
    lower: np.ndarray,
    has_pairs: np.ndarray,
    margin: float,
    detection: float,
) -> np.ndarray:
    """Pairs (indices, among those with collision pairs) to look at again: never looked at
    (NaN delta), near ones that moved by more than half the margin, far ones whose bound is
    within detection."""
    with np.errstate(invalid="ignore"):
        stale = np.where(near, delta > 0.5 * margin, lower - delta <= detection)
    return np.flatnonzero((stale | np.isnan(delta)) & has_pairs)


def pose_fault(pose: np.ndarray, reach: float, orthonormal: float) -> int:
    """What is wrong with a 4x4 ``pose`` as a rigid transform: 0 nothing, 1 not finite, 2 a
    translation beyond ``reach`` (m) or a last row other than [0 0 0 1], 3 a rotation
    farther than ``orthonormal`` from R R^T = I (any entry) or with determinant < 0."""
    if not np.isfinite(pose).all():
        return 1
    if np.abs(pose[:3, 3]).max() > reach or np.any(pose[3] != (0.0, 0.0, 0.0, 1.0)):
        return 2
    rotation = pose[:3, :3]
    if np.abs(rotation @ rotation.T - np.eye(3)).max() > orthonormal:
        return 3
    return 3 if np.linalg.det(rotation) < 0.0 else 0


def misses(
    G: np.ndarray,
    h: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    x: np.ndarray,
    tolerance: float,
    max_speed: float,
) -> bool:
    """Whether ``x`` is not an answer of ``G x <= h, A x = b``: not finite, a component
    beyond ``max_speed``, or a row missed by more than ``tolerance (1 + |rhs|)``."""
    if not bounded(x, max_speed):
        return True
    if not np.all(G @ x - h <= tolerance * (1.0 + np.abs(h))):
        return True
    return not np.all(np.abs(A @ x - b) <= tolerance * (1.0 + np.abs(b)))


class Records:
    """Per collision pair (C,): its distance at its last measurement (NaN: never) and its
    body's pose then, for the bodies ``body`` (C,) of pairs in groups ``group`` (C,) (self
    pairs ``is_self`` are not skipped), ``extent`` (B,) each body's rho (m)."""

    def __init__(
        self,
        body: np.ndarray,
        is_self: np.ndarray,
        group: np.ndarray,
        extent: np.ndarray,
        groups: int,
    ) -> None:
        count = body.size
        self.body, self.is_self, self.group, self.extent = body, is_self, group, extent
        self.groups = groups
        self.last = np.full(count, np.nan)
        self.rotation_ref = np.zeros((count, 3, 3))
        self.translation_ref = np.zeros((count, 3))

    def skip(
        self,
        candidates: np.ndarray,
        rotations: np.ndarray,
        translations: np.ndarray,
        band: float,
    ) -> np.ndarray:
        """The pairs of ``candidates`` (indices) that may be within ``band`` of their group's
        minimum with the bodies now at (``rotations``, ``translations``), in order: a pair
        has moved by at most delta since its record (the bound of :func:`displacement`), so
        it is within ``last +- delta``; its group's minimum is at most U, the least ``last +
        delta`` of the group's candidates; a pair with ``last - delta > U + band`` is left
        out. Pairs with no record and self pairs are kept."""
        recorded = ~self.is_self[candidates] & np.isfinite(self.last[candidates])
        c = candidates[recorded]
        b, last = self.body[c], self.last[c]
        delta = _moved(
            rotations[b],
            translations[b],
            self.rotation_ref[c],
            self.translation_ref[c],
            self.extent[b],
        )
        upper = np.full(self.groups, np.inf)
        np.minimum.at(upper, self.group[c], last + delta)
        kept = np.ones(candidates.size, dtype=bool)
        kept[np.flatnonzero(recorded)[last - delta > upper[self.group[c]] + band]] = False
        return candidates[kept]

    def record(
        self,
        measured: np.ndarray,
        values: np.ndarray,
        rotations: np.ndarray,
        translations: np.ndarray,
    ) -> None:
        """The pairs ``measured`` were found at ``values``, their bodies at these poses."""
        body = self.body[measured]
        self.last[measured] = values
        self.rotation_ref[measured] = rotations[body]
        self.translation_ref[measured] = translations[body]


def bounds(
    rotations: np.ndarray,
    translations: np.ndarray,
    ends: np.ndarray,
    body: np.ndarray,
    outer: np.ndarray,
    inner: np.ndarray,
    centres: np.ndarray,
    radii: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds (m) of body core segments (``ends`` (B, 2, 3) in the bodies'
    frames, ``outer``/``inner`` radii, NaN inner: none) against solid spheres (``centres``
    (C, 3), ``radii``), one entry per pair of ``body`` (C,). See
    :class:`dampath.distances.broad_phase.BroadPhase`."""
    world = np.einsum("bij,bkj->bki", rotations, ends) + translations[:, None, :]
    a = world[body, 0] - centres
    axis = world[body, 1] - world[body, 0]
    length2 = np.einsum("ci,ci->c", axis, axis)
    t = np.clip(-np.einsum("ci,ci->c", a, axis) / np.maximum(length2, 1e-300), 0.0, 1.0)
    nearest = a + t[:, None] * axis
    d_seg = np.sqrt(np.einsum("ci,ci->c", nearest, nearest))
    tip = a + axis
    far = np.sqrt(np.maximum(np.einsum("ci,ci->c", a, a), np.einsum("ci,ci->c", tip, tip)))
    upper = np.where(np.isnan(inner), far + outer, np.maximum(d_seg - inner, 0.0))
    return d_seg - outer - radii, upper


def look(
    rotations: np.ndarray,
    translations: np.ndarray,
    ends: np.ndarray,
    body: np.ndarray,
    outer: np.ndarray,
    inner: np.ndarray,
    centres: np.ndarray,
    radii: np.ndarray,
    starts: np.ndarray,
    stops: np.ndarray,
    groups: np.ndarray,
    band: float,
    margin: float,
    detection: float,
    wanted: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """For each scene group of ``groups`` (its pairs ``starts[g]:stops[g]``): its best lower
    bound, and whether it is far (best lower bound beyond detection + margin); for a group
    that is not, mark in ``wanted`` its pairs whose lower bound is within the group's best
    upper bound + band + margin."""
    best_lower, far = np.empty(groups.size), np.zeros(groups.size, dtype=bool)
    for a, g in enumerate(groups.tolist()):
        pairs = slice(starts[g], stops[g])
        lower, upper = bounds(
            rotations,
            translations,
            ends,
            body[pairs],
            outer[pairs],
            inner[pairs],
            centres[pairs],
            radii[pairs],
        )
        best_lower[a] = lower.min()
        far[a] = best_lower[a] > detection + margin
        if not far[a]:
            wanted[starts[g] + np.flatnonzero(lower <= upper.min() + band + margin)] = True
    return best_lower, far


class Lookout:
    """The distance engine's looks at the monitored pairs that are due
    (:mod:`dampath.distances.engine`), before and after measuring, in one call each.

    Per monitored pair g (P of them): its collision pairs ``starts[g]:stops[g]`` and
    whether it is a pair of two robot bodies (``two``). The broad phase's arrays per scene
    collision pair (``ends``, ``body``, ``outer``, ``inner``, ``centres``, ``radii``:
    :class:`dampath.distances.broad_phase.BroadPhase`, the arithmetic of :func:`look`); the
    coherence's arrays of the last looks (``second``, ``side_body``, ``rotation_ref``,
    ``translation_ref``, ``lower_ref``, ``near_ref``: :class:`dampath.distances.coherence.
    Coherence`), written in place; the engine's ``records`` (:class:`Records`). It holds
    the candidates: per collision pair, whether it is tracked every tick (``candidates``).
    ``coherent=False`` rules no fresh candidate out by its record (the reference engine).
    """

    def __init__(
        self,
        starts: np.ndarray,
        stops: np.ndarray,
        two: np.ndarray,
        broad: tuple[np.ndarray, ...],
        coherence: tuple[np.ndarray, ...],
        records: Records,
        band: float,
        margin: float,
        detection: float,
        coherent: bool,
    ) -> None:
        self.starts, self.stops, self.two = starts, stops, two
        self.broad, self.coherence, self.records = broad, coherence, records
        self.band, self.margin, self.detection, self.coherent = band, margin, detection, coherent
        self.candidates = np.zeros(int(stops.max(initial=0)), dtype=bool)

    def look(
        self,
        due: np.ndarray,
        rotations: np.ndarray,
        translations: np.ndarray,
        measured: np.ndarray,
    ) -> np.ndarray:
        """The collision pairs to measure (increasing) when the monitored pairs ``due`` are
        looked at again, the bodies at (``rotations``, ``translations``), and ``measured``
        the steady candidates that their records keep: a due pair's collision pairs that
        may be within the detection distance and the margin are measured, a due scene pair
        whose bound is beyond it is recorded far (its candidates cleared)."""
        wanted = np.zeros(self.candidates.size, dtype=bool)
        wanted[measured] = True
        looked = pairs_of(self.starts, self.stops, due)
        wanted[looked] = False
        self.candidates[looked] = False
        two = self.two[due]
        wanted[self.starts[due[two]]] = True  # a pair of two bodies: one pair, measured
        scene = due[~two]
        if scene.size:
            bounds = (self.starts, self.stops, scene, self.band, self.margin, self.detection)
            lower, far = look(rotations, translations, *self.broad, *bounds, wanted)
            self._looked(scene[far], rotations, translations, lower[far], np.zeros(far.sum(), bool))
        if self.coherent:  # of the new candidates, those that their records rule out
            fresh = looked[wanted[looked]]
            wanted[fresh] = False
            band = self.band + self.margin
            wanted[self.records.skip(fresh, rotations, translations, band)] = True
        return np.flatnonzero(wanted)

    def settle(
        self,
        due: np.ndarray,
        measured: np.ndarray,
        values: np.ndarray,
        group: np.ndarray,
        d_min: np.ndarray,
        rotations: np.ndarray,
        translations: np.ndarray,
    ) -> np.ndarray:
        """After measuring the pairs ``measured`` (``values``, their monitored pairs
        ``group``, the minima ``d_min``): each measured pair of ``due`` is near (keeps as
        candidates its collision pairs within the margin of its nearest: :func:`settle`) or
        far, and recorded so. The candidates (increasing)."""
        looked_at = due[np.isfinite(d_min[due])]
        near = settle(
            looked_at,
            measured,
            values,
            group,
            d_min,
            self.band,
            self.margin,
            self.detection,
            self.starts,
            self.stops,
            self.candidates,
        )
        self._looked(looked_at, rotations, translations, d_min[looked_at], near)
        return np.flatnonzero(self.candidates)

    def _looked(
        self,
        pairs: np.ndarray,
        rotations: np.ndarray,
        translations: np.ndarray,
        lower: np.ndarray,
        near: np.ndarray,
    ) -> None:
        """Record looks at the monitored pairs ``pairs`` in the coherence's arrays."""
        second, side_body, *refs = self.coherence
        looked(pairs, lower, near, second, side_body, rotations, translations, *refs)


def pairs_of(starts: np.ndarray, stops: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """The collision pairs ``starts[g]:stops[g]`` of the groups ``groups``, in order."""
    ranges = [np.arange(starts[g], stops[g]) for g in groups.tolist()]
    return np.concatenate(ranges).astype(np.int64) if ranges else np.zeros(0, dtype=np.int64)


def looked(
    pairs: np.ndarray,
    lower: np.ndarray,
    near: np.ndarray,
    second: np.ndarray,
    side_body: np.ndarray,
    rotations: np.ndarray,
    translations: np.ndarray,
    rotation_ref: np.ndarray,
    translation_ref: np.ndarray,
    lower_ref: np.ndarray,
    near_ref: np.ndarray,
) -> None:
    """Record a look at the monitored pairs ``pairs`` (k,): their ``lower`` bounds and
    ``near`` flags (k,) into ``lower_ref`` and ``near_ref``, and the poses (``rotations``,
    ``translations``) of the bodies ``side_body`` of their sides (pair g's own side g and
    its ``second[g]``, -1: none) into ``rotation_ref`` and ``translation_ref``."""
    other = second[pairs]
    sides = np.concatenate([pairs, other[other >= 0]])
    rotation_ref[sides] = rotations[side_body[sides]]
    translation_ref[sides] = translations[side_body[sides]]
    lower_ref[pairs] = lower
    near_ref[pairs] = near


def settle(
    groups: np.ndarray,
    active: np.ndarray,
    values: np.ndarray,
    group: np.ndarray,
    d_min: np.ndarray,
    band: float,
    margin: float,
    detection: float,
    starts: np.ndarray,
    stops: np.ndarray,
    candidates: np.ndarray,
) -> np.ndarray:
    """After measuring the pairs ``active`` (their ``values`` and ``group``): each group of
    ``groups`` is near (its minimum within detection + margin) or far; a near one keeps as
    ``candidates`` its measured pairs within band + margin of its minimum, a far one none."""
    for g in groups.tolist():
        candidates[starts[g] : stops[g]] = False
    near = d_min[groups] <= detection + margin
    keep = np.zeros(d_min.size, dtype=bool)
    keep[groups[near]] = True
    candidates[active[keep[group] & (values <= d_min[group] + band + margin)]] = True
    return near


def to_wire(parts: tuple) -> bytes:
    """The bytes of ``parts`` one after the other, as the service sends them: a ``bytes``
    as it is, a float as its float64, an array of floats (or of integers) as its elements
    in C order as float64 (int64); numbers little-endian."""
    out = []
    for part in parts:
        if isinstance(part, bytes):
            out.append(part)
        elif isinstance(part, float):
            out.append(np.float64(part).astype("<f8").tobytes())
        else:
            values = np.asarray(part)
            dtype = "<i8" if values.dtype.kind in "iub" else "<f8"
            out.append(np.ascontiguousarray(values, dtype=dtype).tobytes())
    return b"".join(out)


def from_wire(payload: bytes, offset: int, sizes: tuple, integer: bool) -> tuple:
    """Fresh writable 1-d arrays of ``sizes`` elements each, read one after the other from
    the little-endian float64s (int64s if ``integer``) of ``payload`` from byte
    ``offset``; ValueError if ``payload`` is too short."""
    total = sum(sizes)
    if offset < 0 or offset + 8 * total > len(payload):
        raise ValueError(f"from_wire: {total} values from byte {offset} of {len(payload)}")
    wire = np.dtype("<i8" if integer else "<f8")
    values = np.frombuffer(payload, wire, total, offset).astype(wire.newbyteorder("="))
    return tuple(np.split(values, np.cumsum(sizes)[:-1]))


#: A step reply's header, as :mod:`dampath.protocol` documents and writes it.
REPLY_HEAD = struct.Struct("<BBHIQIIII")


def read_reply(payload: bytes, version: int, timings: tuple, statuses: tuple) -> tuple | None:
    """``(id, fields)`` of a step reply (docs/service.md; written by
    :func:`dampath.protocol.step_reply`) of protocol ``version``, ``fields`` those of a
    ``RemoteResult`` in its order: fresh arrays, ``statuses[code]``, ``timings`` by these
    names; None if ``payload`` is no such reply."""
    try:
        _, found, status, n, ident, a, k, t, m = REPLY_HEAD.unpack_from(payload)
        at = REPLY_HEAD.size + 8 * (n + a + k + t + 1 + m)  # the int64s
        names = payload[at + 8 * (a + k) :].decode().split("\0")[:-1]
    except (struct.error, UnicodeDecodeError):
        return None
    if (found, m, len(names)) != (version, len(timings), a) or status >= len(statuses):
        return None
    if len(payload) < at + 8 * (a + k):
        return None
    floats = from_wire(payload, REPLY_HEAD.size, (n, a, k, t, 1 + m), False)
    qdot, multipliers, duals, task_duals, tail = floats
    active, row_ids = from_wire(payload, at, (a, k), True)
    residual, *values = tail.tolist()
    times = dict(zip(timings, values, strict=True))
    fields = (qdot, active, tuple(names), multipliers, statuses[status], residual, None)
    return ident, (*fields, duals, task_duals, times, row_ids)


#: A step frame's header, as :mod:`dampath.protocol` documents and writes it.
STEP_HEAD = struct.Struct("<BBHIQ")


def read_step(payload: bytes, version: int, n: int) -> tuple | None:
    """``(id, q, xdot_d, dt, target or None)`` of a step frame (docs/service.md; written by
    :func:`dampath.protocol.step_request`) of protocol ``version`` for ``n`` joints: fresh
    arrays (n,), (6,), (4, 4) and a float; None if ``payload`` is no such frame."""
    if len(payload) < STEP_HEAD.size:
        return None
    _, found, flags, joints, ident = STEP_HEAD.unpack_from(payload)
    size = STEP_HEAD.size + 8 * (n + 7 + 16 * (flags & 1))
    if found != version or flags & ~1 or joints != n or len(payload) != size:
        return None
    q, xdot_d, dt, target = from_wire(payload, STEP_HEAD.size, (n, 6, 1, 16 * flags), False)
    return ident, q, xdot_d, dt.item(), target.reshape(4, 4) if flags else None
