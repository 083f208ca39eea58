# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
"""The tick's numeric kernels in C (Cython); :mod:`dampath.kernels.reference` holds the
numpy twin of every function, with the same signature and documentation."""

import numpy as np

from libc.math cimport INFINITY, NAN, sqrt


cdef inline double _row(const double[:, :] J, const double[:, ::1] support, Py_ssize_t joint,
                        double px, double py, double pz, double dx, double dy, double dz,
                        Py_ssize_t c) noexcept nogil:
    cdef double cx = py * dz - pz * dy, cy = pz * dx - px * dz, cz = px * dy - py * dx
    return (dx * J[0, c] + dy * J[1, c] + dz * J[2, c]
            + cx * J[3, c] + cy * J[4, c] + cz * J[5, c]) * support[joint, c]


def point_rows(const double[:, :] J, const double[:, ::1] support, const long[::1] joints,
               const double[:, ::1] points, const double[:, ::1] directions):
    cdef Py_ssize_t k = joints.shape[0], n = J.shape[1], i, c
    out = np.empty((k, n))
    cdef double[:, ::1] rows = out
    for i in range(k):
        for c in range(n):
            rows[i, c] = _row(J, support, joints[i], points[i, 0], points[i, 1], points[i, 2],
                              directions[i, 0], directions[i, 1], directions[i, 2], c)
    return out


def pair_rows(const double[:, :] J, const double[:, ::1] support, const long[::1] body,
              const double[:, ::1] body_points, const long[::1] other,
              const double[:, ::1] other_points, const double[:, ::1] directions):
    cdef Py_ssize_t k = body.shape[0], n = J.shape[1], i, c
    out = np.empty((k, n))
    cdef double[:, ::1] rows = out
    cdef double dx, dy, dz
    for i in range(k):
        dx, dy, dz = directions[i, 0], directions[i, 1], directions[i, 2]
        for c in range(n):
            rows[i, c] = (
                _row(J, support, other[i], other_points[i, 0], other_points[i, 1],
                     other_points[i, 2], dx, dy, dz, c)
                - _row(J, support, body[i], body_points[i, 0], body_points[i, 1],
                       body_points[i, 2], dx, dy, dz, c))
    return out


def manipulability(const double[:, :] J, const double[::1] mask, hessian, double weight,
                   double eps):
    cdef Py_ssize_t n = J.shape[1], r, s, i, c, k
    cdef double[:] H = np.asarray(hessian).ravel(order="C")  # memory order: r + 6 (i + n k)
    cdef double[:, ::1] jac = np.empty((6, n))
    cdef double[:, ::1] W = np.empty((6, n))
    cdef double L[6][6]
    cdef double acc, value
    for r in range(6):
        for c in range(n):
            jac[r, c] = J[r, c] * mask[c]
    for r in range(6):  # Cholesky of A = jac jac^T + eps I, lower triangle
        for s in range(r + 1):
            acc = eps if r == s else 0.0
            for c in range(n):
                acc += jac[r, c] * jac[s, c]
            for i in range(s):
                acc -= L[r][i] * L[s][i]
            if r == s:
                L[r][r] = sqrt(acc) if acc > 0.0 else NAN
            else:
                L[r][s] = acc / L[s][s]
    value = weight
    for r in range(6):
        value /= L[r][r]  # weight / sqrt(det A) = weight / prod diag(L)
    for c in range(n):  # W = A^-1 jac: L y = jac, then L^T w = y
        for r in range(6):
            acc = jac[r, c]
            for i in range(r):
                acc -= L[r][i] * W[i, c]
            W[r, c] = acc / L[r][r]
        for r in range(5, -1, -1):
            acc = W[r, c]
            for i in range(r + 1, 6):
                acc -= L[i][r] * W[i, c]
            W[r, c] = acc / L[r][r]
    grad = np.zeros(n)
    cdef double[::1] g = grad
    for k in range(n):
        acc = 0.0
        for i in range(n):
            for r in range(6):
                acc += W[r, i] * H[r + 6 * (i + n * k)]
        g[k] = -value * acc
    return value, grad


def potential(const double[:, :, ::1] poses, const long[::1] joints, const double[:, ::1] local,
              const double[:, :] J, const double[:, ::1] support, Py_ssize_t count,
              double weight):
    cdef Py_ssize_t n = J.shape[1], a, i, c, j
    cdef double P[2][3]
    cdef double rx, ry, rz, r2, scale, value = 0.0
    grad = np.zeros(n)
    cdef double[::1] g = grad
    for a in range(count):
        for i in range(2):  # the arm's point, then the payload's centre
            j = joints[a + i * count]
            for c in range(3):
                P[i][c] = (poses[j, c, 0] * local[a + i * count, 0]
                           + poses[j, c, 1] * local[a + i * count, 1]
                           + poses[j, c, 2] * local[a + i * count, 2] + poses[j, c, 3])
        rx, ry, rz = P[0][0] - P[1][0], P[0][1] - P[1][1], P[0][2] - P[1][2]
        r2 = rx * rx + ry * ry + rz * rz
        value += weight / r2
        scale = -2.0 * weight / (r2 * r2)
        for c in range(n):
            g[c] += scale * (
                _row(J, support, joints[a], P[0][0], P[0][1], P[0][2], rx, ry, rz, c)
                - _row(J, support, joints[a + count], P[1][0], P[1][1], P[1][2], rx, ry, rz, c))
    return value, grad


cdef inline double _moved(const double[:, :, :] R, const double[:, :] T, Py_ssize_t b,
                          const double[:, :, ::1] R_ref, const double[:, ::1] T_ref,
                          Py_ssize_t s, double extent) noexcept nogil:
    """|t - t_ref| + extent |R - R_ref|_F / sqrt 2: body b now against reference s."""
    cdef Py_ssize_t i, j
    cdef double d, dt = 0.0, dr = 0.0
    for i in range(3):
        d = T[b, i] - T_ref[s, i]
        dt += d * d
        for j in range(3):
            d = R[b, i, j] - R_ref[s, i, j]
            dr += d * d
    return sqrt(dt) + extent * sqrt(dr) / 1.4142135623730951


def displacement(const double[:, :, :] rotations, const double[:, :] translations,
                 const long[::1] body, const long[::1] group, const double[:, :, ::1] rotation_ref,
                 const double[:, ::1] translation_ref, const double[::1] extent,
                 Py_ssize_t groups):
    cdef Py_ssize_t sides = body.shape[0], s
    out = np.zeros(groups)
    cdef double[::1] delta = out
    for s in range(sides):
        delta[group[s]] += _moved(rotations, translations, body[s], rotation_ref,
                                  translation_ref, s, extent[s])
    return out


cpdef group_minima(const long[::1] group, const double[::1] values, Py_ssize_t groups):
    cdef Py_ssize_t k = group.shape[0], i
    d_min_out = np.full(groups, np.inf)
    cdef double[::1] d_min = d_min_out
    for i in range(k):
        if values[i] < d_min[group[i]]:
            d_min[group[i]] = values[i]
    return d_min_out


def finite(const double[:] c, const double[:, :] G, const double[:] h):
    cdef Py_ssize_t i, j
    for i in range(c.shape[0]):
        if not (c[i] - c[i] == 0.0):
            return False
    for i in range(G.shape[0]):
        if not (h[i] - h[i] == 0.0):
            return False
        for j in range(G.shape[1]):
            if not (G[i, j] - G[i, j] == 0.0):
                return False
    return True


def distance_rows(const long[::1] group, const long[::1] rank, const double[::1] distance,
                  const double[:, ::1] rows, long pairs, double safety, double gain, double dt):
    cdef Py_ssize_t k = group.shape[0], n = rows.shape[1], i, j, c
    cdef double scale = -gain / dt
    local_out, order_out = np.empty(k, dtype=np.int64), np.empty(k, dtype=np.int64)
    cdef long[::1] local = local_out, order = order_out
    G_out, h_out, value_out = np.empty((k, n)), np.empty(k), np.empty(k)
    cdef double[:, ::1] G = G_out
    cdef double[::1] h = h_out, value = value_out
    for i in range(k):  # insertion sort by local id, stable (the contacts are few)
        j = i
        while j > 0 and group[order[j - 1]] + pairs * (rank[order[j - 1]] - 1) > \
                group[i] + pairs * (rank[i] - 1):
            order[j] = order[j - 1]
            j -= 1
        order[j] = i
    for i in range(k):
        j = order[i]
        local[i] = group[j] + pairs * (rank[j] - 1)
        value[i] = safety - distance[j]
        h[i] = scale * value[i]
        for c in range(n):
            G[i, c] = -rows[j, c]
    return local_out, G_out, h_out, value_out


def bounded(const double[:] x, double bound):
    cdef Py_ssize_t i
    for i in range(x.shape[0]):
        if not (x[i] - x[i] == 0.0 and -bound <= x[i] <= bound):  # finite, within
            return False
    return True


def daqp_rows(const double[:, :] G, const double[:] h, const double[:, :] A, const double[:] b,
              const long[:] ids, const long[::1] previous):
    cdef Py_ssize_t k = h.shape[0], m = b.shape[0], n = A.shape[1], i, c, lo, hi, mid
    if G.shape[0] != k or G.shape[1] != n or A.shape[0] != m or ids.shape[0] != k:
        raise ValueError(f"daqp_rows: G {G.shape[0]}x{G.shape[1]}, h ({k},), A {m}x{n}, "
                         f"ids ({ids.shape[0]},) do not fit")
    rows_out, upper_out, lower_out = np.empty((k + m, n)), np.empty(k + m), np.empty(k + m)
    sense_out = np.zeros(k + m, dtype=np.intc)
    cdef double[:, ::1] rows = rows_out
    cdef double[::1] upper = upper_out, lower = lower_out
    cdef int[::1] sense = sense_out
    for i in range(k):
        for c in range(n):
            rows[i, c] = G[i, c]
        upper[i], lower[i] = h[i], -1e30
        lo, hi = 0, previous.shape[0]  # previous is sorted: binary search
        while lo < hi:
            mid = (lo + hi) // 2
            if previous[mid] < ids[i]:
                lo = mid + 1
            else:
                hi = mid
        if lo < previous.shape[0] and previous[lo] == ids[i]:
            sense[i] = 1
    for i in range(m):
        for c in range(n):
            rows[k + i, c] = A[i, c]
        upper[k + i], lower[k + i], sense[k + i] = b[i], b[i], 5
    return rows_out, upper_out, lower_out, sense_out


cpdef pair_distances(const double[::1] d_min, const double[::1] lower,
                     const double[::1] delta, has_pairs, const double[::1] reach):
    cdef const unsigned char[::1] has = has_pairs.view(np.uint8)
    cdef Py_ssize_t count = d_min.shape[0], g
    distance_out, exact_out = np.empty(count), np.zeros(count, dtype=bool)
    cdef double[::1] distance = distance_out
    cdef unsigned char[::1] exact = exact_out.view(np.uint8)
    for g in range(count):
        if not has[g]:
            distance[g] = reach[g]
        elif d_min[g] - d_min[g] == 0.0:  # finite: measured now
            distance[g], exact[g] = d_min[g], 1
        else:
            distance[g] = lower[g] - delta[g]
    return distance_out, exact_out


cpdef contacts(const long[::1] group, const double[::1] values, const double[::1] d_min,
               double detection, double band):
    cdef Py_ssize_t count = group.shape[0], k = 0, i, j
    chosen_out = np.empty(count, dtype=np.int64)
    cdef long[::1] chosen = chosen_out
    for i in range(count):
        if values[i] < detection and values[i] <= d_min[group[i]] + band:
            chosen[k] = i
            k += 1
    rank_out = np.ones(k, dtype=np.int64)
    cdef long[::1] rank = rank_out
    for i in range(k):  # the entries are few (a tick's contacts)
        for j in range(i):
            if group[chosen[j]] == group[chosen[i]]:
                if values[chosen[j]] <= values[chosen[i]]:
                    rank[i] += 1
                else:
                    rank[j] += 1
    return chosen_out[:k], rank_out


def summary(const long[::1] measured, const double[::1] values, const long[::1] pair_group,
            const double[::1] lower, const double[::1] delta, has_pairs,
            const double[::1] reach, double detection, double band):
    cdef Py_ssize_t k = measured.shape[0], i
    group_out = np.empty(k, dtype=np.int64)
    cdef long[::1] group = group_out
    for i in range(k):
        group[i] = pair_group[measured[i]]
    d_min = group_minima(group_out, values, lower.shape[0])
    distance, exact = pair_distances(d_min, lower, delta, has_pairs, reach)
    chosen, rank = contacts(group_out, values, d_min, detection, band)
    return group_out, d_min, distance, exact, chosen, rank


def body_poses(const double[:, :, :] joints, const long[::1] body_joint,
               const double[:, :, ::1] local):
    cdef Py_ssize_t count = body_joint.shape[0], b, r, c, k
    cdef long j
    cdef double acc
    out = np.empty((count, 4, 4))
    cdef double[:, :, ::1] poses = out
    for b in range(count):
        j = body_joint[b]
        for r in range(4):
            for c in range(4):
                acc = 0.0
                for k in range(4):
                    acc = acc + joints[j, r, k] * local[b, k, c]
                poses[b, r, c] = acc
    return out


def look(const double[:, :, :] rotations, const double[:, :] translations,
         const double[:, :, ::1] ends, const long[::1] body, const double[::1] outer,
         const double[::1] inner, const double[:, ::1] centres, const double[::1] radii,
         const long[::1] starts, const long[::1] stops, const long[::1] groups, double band,
         double margin, double detection, wanted):
    cdef Py_ssize_t count = groups.shape[0], a, g, c
    cdef unsigned char[::1] mark = wanted.view(np.uint8)
    lower_out = np.empty(count)
    far_out = np.zeros(count, dtype=bool)
    cdef double[::1] best_lower = lower_out
    cdef unsigned char[::1] far = far_out.view(np.uint8)
    cdef double lo, up, best_up
    for a in range(count):
        g = groups[a]
        best_lower[a] = INFINITY
        best_up = INFINITY
        for c in range(starts[g], stops[g]):  # first pass: the group's best bounds
            lo, up = _bounds(rotations, translations, ends, body[c], outer[c], inner[c],
                             centres[c, 0], centres[c, 1], centres[c, 2], radii[c])
            if lo < best_lower[a]:
                best_lower[a] = lo
            if up < best_up:
                best_up = up
        if best_lower[a] > detection + margin:
            far[a] = 1
            continue
        for c in range(starts[g], stops[g]):  # second pass: the candidates
            lo, up = _bounds(rotations, translations, ends, body[c], outer[c], inner[c],
                             centres[c, 0], centres[c, 1], centres[c, 2], radii[c])
            if lo <= best_up + band + margin:
                mark[c] = 1
    return lower_out, far_out


cdef inline (double, double) _bounds(const double[:, :, :] R, const double[:, :] T,
                                     const double[:, :, ::1] ends, long b, double outer,
                                     double inner, double cx, double cy, double cz,
                                     double radius) noexcept nogil:
    """Lower and upper bounds of a body's core segment (world) against a solid's sphere."""
    cdef double p0[3]
    cdef double p1[3]
    cdef Py_ssize_t i
    for i in range(3):
        p0[i] = R[b, i, 0] * ends[b, 0, 0] + R[b, i, 1] * ends[b, 0, 1] + R[b, i, 2] * ends[b, 0, 2] + T[b, i]
        p1[i] = R[b, i, 0] * ends[b, 1, 0] + R[b, i, 1] * ends[b, 1, 1] + R[b, i, 2] * ends[b, 1, 2] + T[b, i]
    cdef double ax = p0[0] - cx, ay = p0[1] - cy, az = p0[2] - cz  # centre to a
    cdef double ux = p1[0] - p0[0], uy = p1[1] - p0[1], uz = p1[2] - p0[2]
    cdef double length2 = ux * ux + uy * uy + uz * uz
    cdef double t = -(ax * ux + ay * uy + az * uz) / (length2 if length2 > 1e-300 else 1e-300)
    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    cdef double dx = ax + t * ux, dy = ay + t * uy, dz = az + t * uz
    cdef double d_seg = sqrt(dx * dx + dy * dy + dz * dz)
    cdef double far2, e2, upper
    if inner != inner:  # no inner ball: the far end of the segment
        far2 = ax * ax + ay * ay + az * az
        e2 = (ax + ux) ** 2 + (ay + uy) ** 2 + (az + uz) ** 2
        upper = sqrt(far2 if far2 > e2 else e2) + outer
    else:
        upper = d_seg - inner if d_seg > inner else 0.0
    return d_seg - outer - radius, upper


def settle(const long[::1] groups, const long[::1] active, const double[::1] values,
           const long[::1] group, const double[::1] d_min, double band, double margin,
           double detection, const long[::1] starts, const long[::1] stops, candidates):
    cdef Py_ssize_t count = groups.shape[0], a, g, c, i
    cdef unsigned char[::1] mark = candidates.view(np.uint8)  # cleared, then the near ones
    near_out = np.zeros(count, dtype=bool)
    cdef unsigned char[::1] near = near_out.view(np.uint8)
    cdef unsigned char[::1] keep = np.zeros(d_min.shape[0], dtype=np.uint8)
    for a in range(count):
        g = groups[a]
        for c in range(starts[g], stops[g]):
            mark[c] = 0
        if d_min[g] <= detection + margin:
            near[a] = 1
            keep[g] = 1
    for i in range(active.shape[0]):
        g = group[i]
        if keep[g] and values[i] <= d_min[g] + band + margin:
            mark[active[i]] = 1
    return near_out


def pose_fault(const double[:, :] pose, double reach, double orthonormal):
    cdef Py_ssize_t i, j, k
    cdef double acc, det
    for i in range(4):
        for j in range(4):
            if not (pose[i, j] - pose[i, j] == 0.0):  # NaN or infinite
                return 1
    for i in range(3):
        if not (-reach <= pose[i, 3] <= reach):
            return 2
    if pose[3, 0] != 0.0 or pose[3, 1] != 0.0 or pose[3, 2] != 0.0 or pose[3, 3] != 1.0:
        return 2
    for i in range(3):
        for j in range(3):
            acc = -1.0 if i == j else 0.0
            for k in range(3):
                acc += pose[i, k] * pose[j, k]
            if not (-orthonormal <= acc <= orthonormal):
                return 3
    det = (pose[0, 0] * (pose[1, 1] * pose[2, 2] - pose[1, 2] * pose[2, 1])
           - pose[0, 1] * (pose[1, 0] * pose[2, 2] - pose[1, 2] * pose[2, 0])
           + pose[0, 2] * (pose[1, 0] * pose[2, 1] - pose[1, 1] * pose[2, 0]))
    return 3 if det < 0.0 else 0


def misses(const double[:, :] G, const double[:] h, const double[:, :] A, const double[:] b,
           const double[:] x, double tolerance, double max_speed):
    cdef Py_ssize_t n = x.shape[0], i, c
    cdef double acc, bound
    for c in range(n):
        if not (x[c] == x[c]) or x[c] > max_speed or x[c] < -max_speed:  # NaN or too fast
            return True
    for i in range(G.shape[0]):
        acc = -h[i]
        for c in range(n):
            acc += G[i, c] * x[c]
        bound = tolerance * (1.0 + (h[i] if h[i] >= 0.0 else -h[i]))
        if not acc <= bound:
            return True
    for i in range(A.shape[0]):
        acc = -b[i]
        for c in range(n):
            acc += A[i, c] * x[c]
        bound = tolerance * (1.0 + (b[i] if b[i] >= 0.0 else -b[i]))
        if not (acc <= bound and -acc <= bound):
            return True
    return False


cdef class Records:
    cdef const long[::1] body
    cdef const long[::1] group
    cdef const unsigned char[::1] is_self
    cdef const double[::1] extent
    cdef double[::1] last
    cdef double[::1] delta
    cdef double[::1] upper
    cdef double[:, :, ::1] rotation_ref
    cdef double[:, ::1] translation_ref

    def __init__(self, body, is_self, group, extent, Py_ssize_t groups):
        count = body.shape[0]
        self.body, self.group = body, group
        self.is_self, self.extent = is_self.view(np.uint8), extent
        self.last = np.full(count, NAN)
        self.delta = np.zeros(count)
        self.upper = np.zeros(groups)
        self.rotation_ref = np.zeros((count, 3, 3))
        self.translation_ref = np.zeros((count, 3))

    def skip(self, const long[::1] candidates, const double[:, :, :] rotations,
             const double[:, :] translations, double band):
        cdef const unsigned char[::1] is_self = self.is_self
        cdef const long[::1] body = self.body, group = self.group
        cdef double[::1] last = self.last, delta = self.delta, upper = self.upper
        cdef double[:, :, ::1] R = self.rotation_ref
        cdef double[:, ::1] T = self.translation_ref
        cdef Py_ssize_t count = candidates.shape[0], k, c, i, n = 0
        kept_out = np.empty(count, dtype=np.int64)
        cdef long[::1] kept = kept_out
        for i in range(upper.shape[0]):
            upper[i] = INFINITY
        for k in range(count):  # the pairs with a record: displacement, upper bounds
            c = candidates[k]
            if is_self[c] or last[c] != last[c]:
                continue
            delta[c] = _moved(rotations, translations, body[c], R, T, c, self.extent[body[c]])
            if last[c] + delta[c] < upper[group[c]]:
                upper[group[c]] = last[c] + delta[c]
        for k in range(count):
            c = candidates[k]
            if is_self[c] or last[c] != last[c] or last[c] - delta[c] <= upper[group[c]] + band:
                kept[n] = c
                n += 1
        return kept_out[:n]

    def record(self, const long[::1] measured, const double[::1] values,
               const double[:, :, :] rotations, const double[:, :] translations):
        cdef Py_ssize_t k, c, b, i, j
        for k in range(measured.shape[0]):
            c = measured[k]
            b = self.body[c]
            self.last[c] = values[k]
            for i in range(3):
                self.translation_ref[c, i] = translations[b, i]
                for j in range(3):
                    self.rotation_ref[c, i, j] = rotations[b, i, j]


def due(delta, near, lower, has_pairs, double margin, double detection):
    return _due(delta, near.view(np.uint8), lower, has_pairs.view(np.uint8), margin, detection)


cdef _due(const double[::1] delta, const unsigned char[::1] near, const double[::1] lower,
          const unsigned char[::1] has_pairs, double margin, double detection):
    cdef Py_ssize_t count = delta.shape[0], g, n = 0
    cdef double d
    cdef bint stale
    out = np.empty(count, dtype=np.int64)
    cdef long[::1] chosen = out
    for g in range(count):
        if not has_pairs[g]:
            continue
        d = delta[g]
        if d != d:  # never looked at
            stale = True
        elif near[g]:
            stale = d > 0.5 * margin
        else:
            stale = lower[g] - d <= detection
        if stale:
            chosen[n] = g
            n += 1
    return out[:n]
