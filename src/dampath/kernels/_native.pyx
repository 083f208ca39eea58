# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
"""The tick's numeric kernels in C (Cython); :mod:`dampath.kernels.reference` holds the
numpy twin of every function, with the same signature and documentation.

The kernels of every tick reach their arrays by pointer (``F1``.. below): a typed
memoryview costs ~120 ns to take from a numpy array, a pointer ~5 ns (measured: 7 arrays,
0.88 us against 0.06 us), and a tick passes some eighty arrays. ``pose_fault`` keeps
memoryviews (one 4x4 pose)."""

import sys

import numpy as np

cimport numpy as cnp
from cpython.bytes cimport (PyBytes_AS_STRING, PyBytes_CheckExact, PyBytes_FromStringAndSize,
                            PyBytes_GET_SIZE)
from cpython.float cimport PyFloat_AS_DOUBLE, PyFloat_Check
from cpython.ref cimport Py_INCREF
from cpython.tuple cimport PyTuple_New, PyTuple_SET_ITEM
from libc.math cimport INFINITY, NAN, M_PI, acos, atan2, pow, sin, sqrt
from libc.stdint cimport int64_t
from libc.string cimport memcpy

cnp.import_array()


# Arrays by pointer, strides in elements (any layout: Pinocchio's J is column-major, the
# rotations are slices of the poses).
ctypedef struct F1:
    double* p
    Py_ssize_t n, s

ctypedef struct F2:
    double* p
    Py_ssize_t n0, n1, s0, s1

ctypedef struct F3:
    double* p
    Py_ssize_t n0, n1, n2, s0, s1, s2

ctypedef struct I1:
    int64_t* p
    Py_ssize_t n, s

ctypedef struct B1:
    unsigned char* p
    Py_ssize_t n, s


cdef cnp.ndarray _array(object a, int kind, int ndim):
    """``a`` as an array of ``ndim`` dimensions and type ``kind``, or TypeError."""
    if not cnp.PyArray_Check(a):
        raise TypeError(f"a numpy array is needed, got {type(a).__name__}")
    cdef cnp.ndarray x = <cnp.ndarray>a
    cdef int found = cnp.PyArray_TYPE(x)
    if kind == cnp.NPY_BOOL and found == cnp.NPY_UINT8:
        found = cnp.NPY_BOOL
    if found != kind or cnp.PyArray_NDIM(x) != ndim:
        want = np.dtype(cnp.PyArray_DescrFromType(kind))
        raise TypeError(f"an array of {ndim} dimensions of {want} is needed, got {a.dtype} of "
                        f"shape {a.shape}")
    return x


cdef void* _view(object a, int kind, int ndim, Py_ssize_t* n, Py_ssize_t* s,
                 Py_ssize_t item) except? NULL:
    """The data of ``a`` (:func:`_array`), its shape into ``n`` and its strides in items of
    ``item`` bytes into ``s``. An array the loops cannot read by index (not aligned, not
    in the machine's byte order, or a stride that is no multiple of the item, as a field
    of a record array) is a TypeError: the library's boundary copies such inputs
    (:func:`dampath.errors.as_array`), so a kernel never reads the wrong addresses."""
    cdef cnp.ndarray x = _array(a, kind, ndim)
    cdef int i
    if not (cnp.PyArray_ISALIGNED(x) and cnp.PyArray_ISNOTSWAPPED(x)):
        raise TypeError(f"an aligned array in native byte order is needed, got {a.dtype}")
    for i in range(ndim):
        if cnp.PyArray_STRIDE(x, i) % item:
            raise TypeError(f"strides {a.strides} are no multiple of {item} bytes")
        n[i], s[i] = cnp.PyArray_DIM(x, i), cnp.PyArray_STRIDE(x, i) // item
    return cnp.PyArray_DATA(x)


cdef inline F1 f1(object a) except *:
    cdef F1 v
    v.p = <double*>_view(a, cnp.NPY_DOUBLE, 1, &v.n, &v.s, 8)
    return v


cdef inline F2 f2(object a) except *:
    cdef F2 v
    cdef Py_ssize_t n[2]
    cdef Py_ssize_t s[2]
    v.p = <double*>_view(a, cnp.NPY_DOUBLE, 2, n, s, 8)
    v.n0, v.n1, v.s0, v.s1 = n[0], n[1], s[0], s[1]
    return v


cdef inline F3 f3(object a) except *:
    cdef F3 v
    cdef Py_ssize_t n[3]
    cdef Py_ssize_t s[3]
    v.p = <double*>_view(a, cnp.NPY_DOUBLE, 3, n, s, 8)
    v.n0, v.n1, v.n2, v.s0, v.s1, v.s2 = n[0], n[1], n[2], s[0], s[1], s[2]
    return v


cdef inline I1 i1(object a) except *:
    cdef I1 v
    v.p = <int64_t*>_view(a, cnp.NPY_INT64, 1, &v.n, &v.s, 8)
    return v


cdef inline B1 b1(object a) except *:
    cdef B1 v
    v.p = <unsigned char*>_view(a, cnp.NPY_BOOL, 1, &v.n, &v.s, 1)
    return v


cdef inline double at1(F1 a, Py_ssize_t i) noexcept nogil:
    return a.p[i * a.s]


cdef inline double at2(F2 a, Py_ssize_t i, Py_ssize_t j) noexcept nogil:
    return a.p[i * a.s0 + j * a.s1]


cdef inline double at3(F3 a, Py_ssize_t i, Py_ssize_t j, Py_ssize_t k) noexcept nogil:
    return a.p[i * a.s0 + j * a.s1 + k * a.s2]


cdef inline int64_t ix(I1 a, Py_ssize_t i) noexcept nogil:
    return a.p[i * a.s]


cdef inline cnp.ndarray _new(int kind, Py_ssize_t n0, Py_ssize_t n1=-1, Py_ssize_t n2=-1):
    """A new C-ordered array of type ``kind`` and shape (n0[, n1[, n2]])."""
    cdef cnp.npy_intp dims[3]
    dims[0], dims[1], dims[2] = n0, n1, n2
    return cnp.PyArray_EMPTY(1 if n1 < 0 else (2 if n2 < 0 else 3), dims, kind, 0)


cdef inline double* dp(cnp.ndarray a) noexcept:
    return <double*>cnp.PyArray_DATA(a)


cdef inline int64_t* lp(cnp.ndarray a) noexcept:
    return <int64_t*>cnp.PyArray_DATA(a)


cdef inline unsigned char* bp(cnp.ndarray a) noexcept:
    return <unsigned char*>cnp.PyArray_DATA(a)


cdef inline void _need(bint ok, str what) except *:
    if not ok:
        raise ValueError(what)


cdef inline double _row(F2 J, F2 support, Py_ssize_t joint, double px, double py, double pz,
                        double dx, double dy, double dz, Py_ssize_t c) noexcept nogil:
    cdef double cx = py * dz - pz * dy, cy = pz * dx - px * dz, cz = px * dy - py * dx
    return (dx * at2(J, 0, c) + dy * at2(J, 1, c) + dz * at2(J, 2, c)
            + cx * at2(J, 3, c) + cy * at2(J, 4, c) + cz * at2(J, 5, c)) * at2(support, joint, c)


cdef inline double _excess(F2 A, F1 x, F1 b, Py_ssize_t i) noexcept nogil:
    """Row i of A x - b."""
    cdef double acc = -at1(b, i)
    cdef Py_ssize_t c
    for c in range(A.n1):
        acc += at2(A, i, c) * at1(x, c)
    return acc


cdef inline bint _within(F1 x, double bound) noexcept nogil:
    """Whether every entry of x is finite and at most ``bound`` in magnitude."""
    cdef Py_ssize_t i
    for i in range(x.n):
        if not (at1(x, i) - at1(x, i) == 0.0 and -bound <= at1(x, i) <= bound):
            return False
    return True


def point_rows(J_, support_, joints_, points_, directions_):
    cdef F2 J = f2(J_), support = f2(support_), points = f2(points_), directions = f2(directions_)
    cdef I1 joints = i1(joints_)
    cdef Py_ssize_t k = joints.n, n = J.n1, i, c
    out = _new(cnp.NPY_DOUBLE, k, n)
    cdef double* rows = dp(out)
    for i in range(k):
        for c in range(n):
            rows[i * n + c] = _row(J, support, ix(joints, i), at2(points, i, 0), at2(points, i, 1),
                                   at2(points, i, 2), at2(directions, i, 0),
                                   at2(directions, i, 1), at2(directions, i, 2), c)
    return out


def pair_rows(J_, support_, body_joint_, other_joint_, pairs_, body_points_, other_points_,
              directions_):
    cdef F2 J = f2(J_), support = f2(support_), body_points = f2(body_points_)
    cdef F2 other_points = f2(other_points_), directions = f2(directions_)
    cdef I1 body = i1(body_joint_), other = i1(other_joint_), pairs = i1(pairs_)
    cdef Py_ssize_t k = pairs.n, n = J.n1, i, c
    cdef int64_t p
    for i in range(k):
        _need(0 <= ix(pairs, i) < body.n and ix(pairs, i) < other.n,
              "pair_rows: a pair outside the joint tables")
    out = _new(cnp.NPY_DOUBLE, k, n)
    cdef double* rows = dp(out)
    cdef double dx, dy, dz
    for i in range(k):
        p = ix(pairs, i)
        dx, dy, dz = at2(directions, i, 0), at2(directions, i, 1), at2(directions, i, 2)
        for c in range(n):
            rows[i * n + c] = (
                _row(J, support, ix(other, p), at2(other_points, i, 0), at2(other_points, i, 1),
                     at2(other_points, i, 2), dx, dy, dz, c)
                - _row(J, support, ix(body, p), at2(body_points, i, 0), at2(body_points, i, 1),
                       at2(body_points, i, 2), dx, dy, dz, c))
    return out


def manipulability(J_, mask_, double weight, double eps):
    cdef F2 J = f2(J_)
    cdef F1 mask = f1(mask_)
    cdef Py_ssize_t n = J.n1, r, s, i, c, k
    _need(J.n0 == 6 and mask.n == n, "manipulability: J (6, n) and mask (n,) are needed")
    jac_, W_ = _new(cnp.NPY_DOUBLE, 6, n), _new(cnp.NPY_DOUBLE, 6, n)
    cdef double* jac = dp(jac_)
    cdef double* W = dp(W_)
    cdef double L[6][6]
    cdef double acc, value, vk0, vk1, vk2, wk0, wk1, wk2, vi0, vi1, vi2, wi0, wi1, wi2
    for r in range(6):
        for c in range(n):
            jac[r * n + c] = at2(J, r, c) * at1(mask, c)
    for r in range(6):  # Cholesky of A = jac jac^T + eps I, lower triangle
        for s in range(r + 1):
            acc = eps if r == s else 0.0
            for c in range(n):
                acc += jac[r * n + c] * jac[s * n + c]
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
            acc = jac[r * n + c]
            for i in range(r):
                acc -= L[r][i] * W[i * n + c]
            W[r * n + c] = acc / L[r][r]
        for r in range(5, -1, -1):
            acc = W[r * n + c]
            for i in range(r + 1, 6):
                acc -= L[i][r] * W[i * n + c]
            W[r * n + c] = acc / L[r][r]
    grad = _new(cnp.NPY_DOUBLE, n)
    cdef double* g = dp(grad)
    for k in range(n):  # dJ_i/dq_k = S_k x S_i for the tool's dofs k < i, else 0
        acc = 0.0
        if at1(mask, k) != 0.0:
            vk0, vk1, vk2 = at2(J, 0, k), at2(J, 1, k), at2(J, 2, k)
            wk0, wk1, wk2 = at2(J, 3, k), at2(J, 4, k), at2(J, 5, k)
            for i in range(k + 1, n):
                if at1(mask, i) == 0.0:
                    continue
                vi0, vi1, vi2 = at2(J, 0, i), at2(J, 1, i), at2(J, 2, i)
                wi0, wi1, wi2 = at2(J, 3, i), at2(J, 4, i), at2(J, 5, i)
                acc += (W[i] * ((wk1 * vi2 - wk2 * vi1) + (vk1 * wi2 - vk2 * wi1))
                        + W[n + i] * ((wk2 * vi0 - wk0 * vi2) + (vk2 * wi0 - vk0 * wi2))
                        + W[2 * n + i] * ((wk0 * vi1 - wk1 * vi0) + (vk0 * wi1 - vk1 * wi0))
                        + W[3 * n + i] * (wk1 * wi2 - wk2 * wi1)
                        + W[4 * n + i] * (wk2 * wi0 - wk0 * wi2)
                        + W[5 * n + i] * (wk0 * wi1 - wk1 * wi0))
        g[k] = -value * acc
    return value, grad


def potential(poses_, joints_, local_, J_, support_, Py_ssize_t count, double weight):
    cdef F3 poses = f3(poses_)
    cdef I1 joints = i1(joints_)
    cdef F2 local = f2(local_), J = f2(J_), support = f2(support_)
    cdef Py_ssize_t n = J.n1, a, i, c, j, p
    cdef double P[2][3]
    cdef double rx, ry, rz, r2, scale, value = 0.0
    grad = np.zeros(n)
    cdef double* g = dp(grad)
    for a in range(count):
        for i in range(2):  # the arm's point, then the payload's centre
            p = a + i * count
            j = ix(joints, p)
            for c in range(3):
                P[i][c] = (at3(poses, j, c, 0) * at2(local, p, 0)
                           + at3(poses, j, c, 1) * at2(local, p, 1)
                           + at3(poses, j, c, 2) * at2(local, p, 2) + at3(poses, j, c, 3))
        rx, ry, rz = P[0][0] - P[1][0], P[0][1] - P[1][1], P[0][2] - P[1][2]
        r2 = rx * rx + ry * ry + rz * rz
        value += weight / r2
        scale = -2.0 * weight / (r2 * r2)
        for c in range(n):
            g[c] += scale * (
                _row(J, support, ix(joints, a), P[0][0], P[0][1], P[0][2], rx, ry, rz, c)
                - _row(J, support, ix(joints, a + count), P[1][0], P[1][1], P[1][2], rx, ry, rz, c))
    return value, grad


cdef inline double _moved(F3 R, F2 T, Py_ssize_t b, F3 R_ref, F2 T_ref, Py_ssize_t s,
                          double extent) noexcept nogil:
    """|t - t_ref| + extent |R - R_ref|_F / sqrt 2: body b now against reference s."""
    cdef Py_ssize_t i, j
    cdef double d, dt = 0.0, dr = 0.0
    for i in range(3):
        d = at2(T, b, i) - at2(T_ref, s, i)
        dt += d * d
        for j in range(3):
            d = at3(R, b, i, j) - at3(R_ref, s, i, j)
            dr += d * d
    return sqrt(dt) + extent * sqrt(dr) / 1.4142135623730951


def displacement(rotations, translations, body_, group_, rotation_ref, translation_ref,
                 extent_, Py_ssize_t groups):
    cdef F3 R = f3(rotations), R_ref = f3(rotation_ref)
    cdef F2 T = f2(translations), T_ref = f2(translation_ref)
    cdef I1 body = i1(body_), group = i1(group_)
    cdef F1 extent = f1(extent_)
    cdef Py_ssize_t s
    out = np.zeros(groups)
    cdef double* delta = dp(out)
    for s in range(body.n):
        delta[ix(group, s)] += _moved(R, T, ix(body, s), R_ref, T_ref, s, at1(extent, s))
    return out


def group_minima(group_, values_, Py_ssize_t groups):
    d_min = _new(cnp.NPY_DOUBLE, groups)
    _group_minima(i1(group_), f1(values_), dp(d_min), groups)
    return d_min


cdef void _group_minima(I1 group, F1 values, double* d_min, Py_ssize_t groups) noexcept nogil:
    cdef Py_ssize_t i
    for i in range(groups):
        d_min[i] = INFINITY
    for i in range(group.n):
        if at1(values, i) < d_min[ix(group, i)]:
            d_min[ix(group, i)] = at1(values, i)


def finite(c_, G_, h_):
    cdef F1 c = f1(c_), h = f1(h_)
    cdef F2 G = f2(G_)
    cdef Py_ssize_t i, j
    if not (_within(c, INFINITY) and _within(h, INFINITY)):
        return False
    for i in range(G.n0):
        for j in range(G.n1):
            if not (at2(G, i, j) - at2(G, i, j) == 0.0):
                return False
    return True


def distance_rows(group_, rank_, distance_, rows_, int64_t pairs, double safety, double gain,
                  double dt, velocity_, double recovery):
    cdef I1 group = i1(group_), rank = i1(rank_)
    cdef F1 distance = f1(distance_), velocity = f1(velocity_)
    cdef F2 rows = f2(rows_)
    cdef Py_ssize_t k = group.n, n = rows.n1, i, j, c
    cdef double scale = -gain / dt, reach
    _need(velocity.n == n, "distance_rows: one velocity limit per column of the rows")
    local_, order_ = _new(cnp.NPY_INT64, k), _new(cnp.NPY_INT64, k)
    G_, h_, value_ = _new(cnp.NPY_DOUBLE, k, n), _new(cnp.NPY_DOUBLE, k), _new(cnp.NPY_DOUBLE, k)
    gains_ = _new(cnp.NPY_DOUBLE, k)
    cdef double* gains = dp(gains_)
    cdef int64_t* local = lp(local_)
    cdef int64_t* order = lp(order_)
    cdef double* G = dp(G_)
    cdef double* h = dp(h_)
    cdef double* value = dp(value_)
    for i in range(k):
        local[i] = ix(group, i) + pairs * (ix(rank, i) - 1)
    for i in range(k):  # insertion sort by local id, stable (the contacts are few)
        j = i
        while j > 0 and local[order[j - 1]] > local[i]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = i
    for i in range(k):
        j = order[i]
        value[i] = safety - at1(distance, j)
        h[i] = scale * value[i]
        gains[i] = gain
        reach = 0.0
        for c in range(n):
            G[i * n + c] = -at2(rows, j, c)
            reach += (G[i * n + c] if G[i * n + c] >= 0.0 else -G[i * n + c]) * at1(velocity, c)
        if h[i] < -recovery * reach:
            h[i] = -recovery * reach
    for i in range(k):
        order[i] = local[order[i]]
    return order_, G_, h_, value_, gains_


def above(x_, double threshold):
    cdef F1 x = f1(x_)
    cdef Py_ssize_t i, n = 0
    out = _new(cnp.NPY_INT64, x.n)
    cdef int64_t* found = lp(out)
    for i in range(x.n):
        if at1(x, i) > threshold:
            found[n] = i
            n += 1
    return out[:n]


def residual_norm(A_, x_, b_):
    cdef F2 A = f2(A_)
    cdef F1 x = f1(x_), b = f1(b_)
    cdef Py_ssize_t i
    cdef double acc, total = 0.0
    _need(A.n0 == b.n and A.n1 == x.n, "residual_norm: A, x and b do not fit")
    for i in range(A.n0):
        acc = _excess(A, x, b, i)
        total += acc * acc
    return sqrt(total)


cdef void _frame_jacobian(F2 J, F2 support, Py_ssize_t joint, double px, double py, double pz,
                         double* jac) noexcept nogil:
    """The 6 x n frame Jacobian at p (world) of the body of ``joint`` (its row of support)."""
    cdef Py_ssize_t n = J.n1, c
    cdef double wx, wy, wz, m
    for c in range(n):
        m = at2(support, joint, c)
        wx, wy, wz = at2(J, 3, c) * m, at2(J, 4, c) * m, at2(J, 5, c) * m
        jac[c] = at2(J, 0, c) * m + (wy * pz - wz * py)
        jac[n + c] = at2(J, 1, c) * m + (wz * px - wx * pz)
        jac[2 * n + c] = at2(J, 2, c) * m + (wx * py - wy * px)
        jac[3 * n + c], jac[4 * n + c], jac[5 * n + c] = wx, wy, wz


def frame_jacobian(J_, support_, point_):
    cdef F2 J = f2(J_)
    cdef F1 support = f1(support_), point = f1(point_)
    _need(J.n0 == 6 and support.n == J.n1 and point.n == 3,
          "frame_jacobian: J (6, n), support (n,) and point (3,) are needed")
    cdef F2 row = F2(support.p, 1, support.n, 0, support.s)
    out = _new(cnp.NPY_DOUBLE, 6, J.n1)
    _frame_jacobian(J, row, 0, at1(point, 0), at1(point, 1), at1(point, 2), dp(out))
    return out


def stack_rows(list parts, list shifts):
    cdef Py_ssize_t total = 0, n = 0, offset = 0, i, c, r, k
    cdef int64_t shift
    cdef I1 ids
    cdef F2 G
    cdef F1 h, value, gain
    for p in parts:
        total += f1(p.h).n
        n = f2(p.G).n1
    ids_, G_ = _new(cnp.NPY_INT64, total), _new(cnp.NPY_DOUBLE, total, n)
    h_, value_, gain_ = _new(cnp.NPY_DOUBLE, total), _new(cnp.NPY_DOUBLE, total), _new(cnp.NPY_DOUBLE, total)
    cdef int64_t* ids_out = lp(ids_)
    cdef double* G_out = dp(G_)
    cdef double* h_out = dp(h_)
    cdef double* value_out = dp(value_)
    cdef double* gain_out = dp(gain_)
    for i in range(len(parts)):
        p, shift = parts[i], shifts[i]
        ids, G, h, value, gain = i1(p.ids), f2(p.G), f1(p.h), f1(p.value), f1(p.gain)
        k = h.n
        _need(ids.n == k and G.n0 == k and G.n1 == n and value.n == k and gain.n == k,
              "stack_rows: a block's ids, G, h, value and gain do not fit")
        for r in range(k):
            ids_out[offset + r] = ix(ids, r) + shift
            h_out[offset + r], value_out[offset + r] = at1(h, r), at1(value, r)
            gain_out[offset + r] = at1(gain, r)
            for c in range(n):
                G_out[(offset + r) * n + c] = at2(G, r, c)
        offset += k
    return ids_, G_, h_, value_, gain_


cdef double _EPS = 2.220446049250313e-16  # DBL_EPSILON
cdef double _PREC = pow(_EPS, 1.0 / 3.0)  # Pinocchio's TaylorSeriesExpansion<double>::precision<2>()


cdef inline double _r(const double* R, int i, int j) noexcept nogil:
    return R[3 * i + j]


cdef void _theta_axis(int i0, double val, const double* R, double* theta,
                      double* axis) noexcept nogil:
    """Pinocchio's ``internal::compute_theta_axis<i0>`` (spatial/log.hxx), near theta = pi."""
    cdef int i1 = (i0 + 1) % 3, i2 = (i0 + 2) % 3
    cdef double s = sqrt(val + _EPS + _EPS * _EPS) * (1.0 if _r(R, i2, i1) >= _r(R, i1, i2) else -1.0)
    cdef double w, norm
    axis[i0] = s / 2.0
    axis[i1] = 1.0 / (2.0 * s) * (_r(R, i1, i0) + _r(R, i0, i1))
    axis[i2] = 1.0 / (2.0 * s) * (_r(R, i2, i0) + _r(R, i0, i2))
    w = 1.0 / (2.0 * s) * (_r(R, i2, i1) - _r(R, i1, i2))
    norm = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2])
    theta[0] = 2.0 * atan2(norm, w)
    axis[0], axis[1], axis[2] = axis[0] / norm, axis[1] / norm, axis[2] / norm


cdef void _log3(const double* Rin, double* out) noexcept nogil:
    """Pinocchio's ``log3`` (spatial/log.hxx, ``log3_impl``), step by step: the rotation
    renormalised, then the nominal formula, its Taylor series near 0, and the axis from
    the diagonal near pi. ``Rin`` row-major 3x3; ``out`` (3,)."""
    cdef double R[9]
    cdef double a[3]
    cdef double axis[3]
    cdef double val[3]
    cdef double norm0, norm1, tr, cos_value, theta, expansion, nsq, t, theta_s
    cdef int i, i0
    norm0 = sqrt(Rin[0] * Rin[0] + Rin[3] * Rin[3] + Rin[6] * Rin[6])
    norm1 = sqrt(Rin[1] * Rin[1] + Rin[4] * Rin[4] + Rin[7] * Rin[7])
    for i in range(3):  # column 0 and column 1 normalised
        R[3 * i] = Rin[3 * i] / norm0
        R[3 * i + 1] = Rin[3 * i + 1] / norm1
    R[2], R[5], R[8] = (R[3] * R[7] - R[6] * R[4], R[6] * R[1] - R[0] * R[7],
                        R[0] * R[4] - R[3] * R[1])  # col2 = col0 x col1
    R[0], R[3], R[6] = (R[4] * R[8] - R[7] * R[5], R[7] * R[2] - R[1] * R[8],
                        R[1] * R[5] - R[4] * R[2])  # col0 = col1 x col2
    tr = R[0] + R[4] + R[8]
    cos_value = (tr - 1.0) / 2.0
    if cos_value < -1.0 + _PREC:  # the singular case, theta near pi
        for i in range(3):
            val[i] = 2.0 * R[4 * i] - tr + 1.0
        if val[0] >= val[1]:
            i0 = 0 if val[0] >= val[2] else 2
        else:
            i0 = 1 if val[1] >= val[2] else 2
        _theta_axis(i0, val[i0], R, &theta_s, axis)
        for i in range(3):
            out[i] = theta_s * axis[i]
        return
    expansion = sqrt(2.0 * (1.0 - cos_value) + _EPS * _EPS)
    if tr <= 3.0 - _PREC:
        theta = acos(cos_value) if tr >= -1.0 + _PREC else M_PI - expansion
    else:
        theta = expansion
    a[0] = 0.5 * (R[7] - R[5])
    a[1] = 0.5 * (R[2] - R[6])
    a[2] = 0.5 * (R[3] - R[1])
    nsq = a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
    if theta >= _PREC:
        t = theta / sin(theta)
    else:
        t = 1.0 + nsq / 6.0 + nsq * nsq * 3.0 / 40.0
    for i in range(3):
        out[i] = t * a[i]


cdef void _dense(F2 a, double* out) noexcept nogil:
    """The entries of ``a``, row-major, into ``out``."""
    cdef Py_ssize_t i, j
    for i in range(a.n0):
        for j in range(a.n1):
            out[a.n1 * i + j] = at2(a, i, j)


def log3(R_):
    cdef F2 R = f2(R_)
    _need(R.n0 == 3 and R.n1 == 3, "log3: a 3x3 rotation is needed")
    cdef double Rm[9]
    _dense(R, Rm)
    out = _new(cnp.NPY_DOUBLE, 3)
    _log3(Rm, dp(out))
    return out


cdef void _pose_error(const double* pose, F2 target, double* error) noexcept nogil:
    """``[p_d - p; log3(R_d R^T)]`` of a row-major 4x4 ``pose`` and a ``target``."""
    cdef double relative[9]
    cdef Py_ssize_t i, j, k
    cdef double acc
    for i in range(3):
        error[i] = at2(target, i, 3) - pose[4 * i + 3]
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc = acc + at2(target, i, k) * pose[4 * j + k]
            relative[3 * i + j] = acc
    _log3(relative, error + 3)


def pose_error(pose_, target_):
    cdef F2 pose = f2(pose_), target = f2(target_)
    _need(pose.n0 == 4 and pose.n1 == 4 and target.n0 == 4 and target.n1 == 4,
          "pose_error: two 4x4 poses are needed")
    cdef double P[16]
    _dense(pose, P)
    out = _new(cnp.NPY_DOUBLE, 6)
    _pose_error(P, target, dp(out))
    return out


def pose_task(poses_, Py_ssize_t joint, placement_, J_, support_, xdot_, double gain, target_):
    cdef F3 poses = f3(poses_)
    cdef F2 placement = f2(placement_), J = f2(J_), support = f2(support_)
    cdef F1 xdot = f1(xdot_)
    _need(poses.n1 == 4 and poses.n2 == 4 and 0 <= joint < poses.n0 and placement.n0 == 4
          and placement.n1 == 4 and J.n0 == 6 and support.n1 == J.n1 and joint < support.n0
          and xdot.n == 6, "pose_task: poses (j, 4, 4), a joint among them, placement (4, 4), "
          "J (6, n), support (j, n) and xdot (6,) are needed")
    cdef double P[16]
    cdef double error[6]
    cdef Py_ssize_t i
    cdef F3 local = F3(placement.p, 1, 4, 4, 0, placement.s0, placement.s1)  # one placement
    _compose(poses, joint, local, 0, P)  # the frame's pose: the joint's, times the placement
    jac_, b_ = _new(cnp.NPY_DOUBLE, 6, J.n1), _new(cnp.NPY_DOUBLE, 6)
    _frame_jacobian(J, support, joint, P[3], P[7], P[11], dp(jac_))
    cdef double* b = dp(b_)
    cdef F2 target
    cdef double position = 0.0, orientation = 0.0
    if target_ is None:
        for i in range(6):
            b[i] = at1(xdot, i)
    else:
        target = f2(target_)
        _need(target.n0 == 4 and target.n1 == 4, "pose_task: target must be 4x4")
        _pose_error(P, target, error)
        for i in range(6):
            b[i] = at1(xdot, i) + gain * error[i]
        position = sqrt(error[0] * error[0] + error[1] * error[1] + error[2] * error[2])
        orientation = sqrt(error[3] * error[3] + error[4] * error[4] + error[5] * error[5])
    return jac_, b_, position, orientation


def homogeneous(list rotations, list translations):
    cdef Py_ssize_t k = len(rotations), a, i, j
    _need(len(translations) == k, "homogeneous: as many rotations as translations are needed")
    out = _new(cnp.NPY_DOUBLE, k, 4, 4)
    cdef double* poses = dp(out)
    cdef F2 R
    cdef F1 t
    for a in range(k):
        R, t = f2(rotations[a]), f1(translations[a])
        _need(R.n0 == 3 and R.n1 == 3 and t.n == 3, "homogeneous: (3, 3) and (3,) are needed")
        for i in range(3):
            for j in range(3):
                poses[16 * a + 4 * i + j] = at2(R, i, j)
            poses[16 * a + 4 * i + 3] = at1(t, i)
            poses[16 * a + 12 + i] = 0.0
        poses[16 * a + 15] = 1.0
    return out


cdef enum:
    MAX_KKT = 64  # joints + task rows + working rows of a KKT system solved here


def equality(M_, J_, G_, c_, b_, h_, grad_, double min_singular):
    cdef F2 M = f2(M_), J = f2(J_), G = f2(G_)
    cdef F1 c = f1(c_), b = f1(b_), h = f1(h_), grad = f1(grad_)
    cdef Py_ssize_t n = M.n0, m = J.n0, w = G.n0, k = m + w, size = n + m + w, i, j, r
    _need(M.n1 == n and J.n1 == n and G.n1 == n and c.n == n and b.n == m and h.n == w
          and grad.n == n, "equality: M, J, G, c, b, h and grad do not fit")
    if k > n:
        return None
    if size > MAX_KKT:  # larger than the stack arrays below: numpy's
        from dampath.kernels import reference
        return reference.equality(M_, J_, G_, c_, b_, h_, grad_, min_singular)
    cdef double A[MAX_KKT][MAX_KKT]  # J_ew diag(M)^-1/2, then its rows orthogonalised
    for r in range(k):
        for j in range(n):
            A[r][j] = (at2(J, r, j) if r < m else at2(G, r - m, j)) / sqrt(at2(M, j, j))
    if not _full_rank(A, k, n, min_singular):
        return None
    cdef double K[MAX_KKT][MAX_KKT]
    cdef double LU[MAX_KKT][MAX_KKT]
    cdef double X[MAX_KKT][2]
    cdef double D[MAX_KKT][2]
    cdef double E[MAX_KKT][2]
    cdef int pivot[MAX_KKT]
    for i in range(size):
        for j in range(size):
            K[i][j] = 0.0
    for i in range(n):
        for j in range(n):
            K[i][j] = at2(M, i, j)
    for r in range(k):
        for j in range(n):
            K[n + r][j] = K[j][n + r] = at2(J, r, j) if r < m else at2(G, r - m, j)
    for i in range(size):
        D[i][0] = -at1(c, i) if i < n else (at1(b, i - n) if i < n + m else at1(h, i - n - m))
        D[i][1] = -at1(grad, i) if i < n else 0.0
        for j in range(size):
            LU[i][j] = K[i][j]
    if not _lu(LU, pivot, size):
        return None
    _lu_solve(LU, pivot, size, D, X)
    for i in range(size):  # one step of iterative refinement
        for r in range(2):
            E[i][r] = D[i][r]
            for j in range(size):
                E[i][r] -= K[i][j] * X[j][r]
    _lu_solve(LU, pivot, size, E, D)
    x_, nu_ = _new(cnp.NPY_DOUBLE, n), _new(cnp.NPY_DOUBLE, k, 2)
    cdef double* x = dp(x_)
    cdef double* nu = dp(nu_)
    for i in range(size):
        for r in range(2):
            X[i][r] += D[i][r]
    for i in range(n):
        x[i] = X[i][0]
    for i in range(k):
        nu[2 * i], nu[2 * i + 1] = X[n + i][0], X[n + i][1]
    return x_, nu_


cdef bint _full_rank(double (*A)[MAX_KKT], Py_ssize_t k, Py_ssize_t n,
                     double min_singular) noexcept nogil:
    """Whether the rows of A (k, n) have singular values of at least ``min_singular`` times
    the largest: one-sided Jacobi (Hestenes) orthogonalises the rows, whose norms are then the
    singular values."""
    cdef Py_ssize_t sweep, p, q, j
    cdef double alpha, beta, gamma, zeta, t, cs, sn, ap, aq, largest = 0.0, smallest = INFINITY
    cdef bint rotated = True
    for sweep in range(60):
        if not rotated:
            break
        rotated = False
        for p in range(k - 1):
            for q in range(p + 1, k):
                alpha = beta = gamma = 0.0
                for j in range(n):
                    alpha += A[p][j] * A[p][j]
                    beta += A[q][j] * A[q][j]
                    gamma += A[p][j] * A[q][j]
                if gamma == 0.0 or not (gamma * gamma > 1e-30 * alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + sqrt(1.0 + zeta * zeta))
                cs = 1.0 / sqrt(1.0 + t * t)
                sn = cs * t
                for j in range(n):
                    ap, aq = A[p][j], A[q][j]
                    A[p][j], A[q][j] = cs * ap - sn * aq, sn * ap + cs * aq
    for p in range(k):
        alpha = 0.0
        for j in range(n):
            alpha += A[p][j] * A[p][j]
        alpha = sqrt(alpha)
        if alpha != alpha:  # not finite
            return False
        largest = alpha if alpha > largest else largest
        smallest = alpha if alpha < smallest else smallest
    return smallest >= min_singular * largest  # false for NaN


cdef bint _lu(double (*LU)[MAX_KKT], int* pivot, Py_ssize_t size) noexcept nogil:
    """LU with partial pivoting in place; False for a zero pivot."""
    cdef Py_ssize_t i, j, r, best
    cdef double t
    for i in range(size):
        best = i
        for r in range(i + 1, size):
            if abs(LU[r][i]) > abs(LU[best][i]):
                best = r
        pivot[i] = best
        if not (LU[best][i] != 0.0 and LU[best][i] == LU[best][i]):
            return False
        if best != i:
            for j in range(size):
                t = LU[i][j]
                LU[i][j] = LU[best][j]
                LU[best][j] = t
        for r in range(i + 1, size):
            LU[r][i] /= LU[i][i]
            for j in range(i + 1, size):
                LU[r][j] -= LU[r][i] * LU[i][j]
    return True


cdef void _lu_solve(double (*LU)[MAX_KKT], int* pivot, Py_ssize_t size, double (*B)[2],
                    double (*X)[2]) noexcept nogil:
    """X = K^-1 B for the two columns of B, from _lu's factors."""
    cdef Py_ssize_t i, j, r
    cdef double t
    for i in range(size):
        X[i][0], X[i][1] = B[i][0], B[i][1]
    for i in range(size):  # the row exchanges, in order
        if pivot[i] != i:
            for r in range(2):
                t = X[i][r]
                X[i][r] = X[pivot[i]][r]
                X[pivot[i]][r] = t
    for i in range(size):  # L y = P b (unit diagonal)
        for j in range(i):
            X[i][0] -= LU[i][j] * X[j][0]
            X[i][1] -= LU[i][j] * X[j][1]
    for i in range(size - 1, -1, -1):  # U x = y
        for j in range(i + 1, size):
            X[i][0] -= LU[i][j] * X[j][0]
            X[i][1] -= LU[i][j] * X[j][1]
        X[i][0] /= LU[i][i]
        X[i][1] /= LU[i][i]


def violations(G_, h_, x_, skip_):
    cdef F2 G = f2(G_)
    cdef F1 h = f1(h_), x = f1(x_)
    cdef I1 skip = i1(skip_)
    cdef Py_ssize_t k = G.n0, i, n = 0, j
    _need(h.n == k and G.n1 == x.n, "violations: G, h and x do not fit")
    excess_, order_ = _new(cnp.NPY_DOUBLE, k), _new(cnp.NPY_INT64, k)
    cdef double* excess = dp(excess_)
    cdef int64_t* order = lp(order_)
    for i in range(k):
        excess[i] = _excess(G, x, h, i)
    for i in range(skip.n):
        excess[ix(skip, i)] = -INFINITY
    for i in range(k):  # missed rows, by decreasing excess (stable: insertion)
        if excess[i] > 1e-9 * (1.0 + abs(at1(h, i))):
            j = n
            while j > 0 and excess[order[j - 1]] < excess[i]:
                order[j] = order[j - 1]
                j -= 1
            order[j] = i
            n += 1
    return order_[:n]


# DAQP reached from C: daqp_quadprog of the installed daqp module, whose structs below are
# those of daqp 0.11.0 (types.h and api.h), bound only for that version (else numpy's twin,
# which goes through daqp.solve); the same call daqp.solve makes, without its wrapper.
ctypedef struct DaqpProblem:
    int n
    int m
    int ms
    double* H
    double* f
    double* A
    double* bupper
    double* blower
    int* sense
    int* break_points
    int nh
    int problem_type

ctypedef struct DaqpSettings:
    double primal_tol
    double dual_tol
    double zero_tol
    double pivot_tol
    double progress_tol
    int cycle_tol
    int iter_limit
    double fval_bound
    double eps_prox
    double eta_prox
    double rho_soft
    double rel_subopt
    double abs_subopt
    double sing_tol
    double refactor_tol
    double time_limit
    double w_soft
    int eq_reduction
    int presolve

ctypedef struct DaqpResult:
    double* x
    double* lam
    double fval
    double soft_slack
    int exitflag
    int iter
    int nodes
    double solve_time
    double setup_time

ctypedef void (*daqp_quadprog_t)(DaqpResult*, DaqpProblem*, DaqpSettings*) noexcept nogil
ctypedef void (*daqp_defaults_t)(DaqpSettings*) noexcept nogil

#: The daqp versions whose structs are those above.
DAQP_VERIFIED = ("0.11.0",)
cdef daqp_quadprog_t _quadprog = NULL
cdef DaqpSettings _defaults
cdef int _bound = 0  # 0 not tried, 1 bound, -1 not bindable


cdef int _bind_daqp() except -2:
    """Find daqp_quadprog and daqp_default_settings in the loaded daqp module."""
    global _quadprog, _bound
    import ctypes
    import importlib.metadata

    import daqp
    _bound = -1
    if importlib.metadata.version("daqp") not in DAQP_VERIFIED:
        return _bound
    try:
        library = ctypes.CDLL(daqp.__file__)
        quadprog = ctypes.cast(library.daqp_quadprog, ctypes.c_void_p).value
        defaults = ctypes.cast(library.daqp_default_settings, ctypes.c_void_p).value
    except (OSError, AttributeError):
        return _bound
    (<daqp_defaults_t><size_t>defaults)(&_defaults)
    _quadprog = <daqp_quadprog_t><size_t>quadprog
    _bound = 1
    return _bound


def daqp_bound():
    """Whether DAQP is reached from C (the installed daqp is a verified version)."""
    return (_bind_daqp() if _bound == 0 else _bound) == 1


def daqp_solve(H_, f_, A_, upper_, lower_, sense_, double primal_tol):
    if not daqp_bound():
        from dampath.kernels import reference
        return reference.daqp_solve(H_, f_, A_, upper_, lower_, sense_, primal_tol)
    cdef F2 H = f2(H_), A = f2(A_)
    cdef F1 f = f1(f_), upper = f1(upper_), lower = f1(lower_)
    cdef cnp.ndarray sense_array = _array(sense_, cnp.NPY_INT, 1)
    cdef Py_ssize_t n = H.n0, m = upper.n
    _need(H.n1 == n and H.s0 == n and H.s1 == 1 and f.n == n and f.s == 1 and A.n0 == m
          and (m == 0 or (A.n1 == n and A.s0 == n and A.s1 == 1)) and lower.n == m
          and upper.s == 1 and lower.s == 1 and cnp.PyArray_DIM(sense_array, 0) == m
          and cnp.PyArray_IS_C_CONTIGUOUS(sense_array),
          "daqp_solve: H (n, n), f (n,), A (m, n), upper, lower, sense (m,), C-ordered")
    x_, lam_ = _new(cnp.NPY_DOUBLE, n), np.zeros(m)  # DAQP leaves them unset when it fails
    cdef DaqpProblem problem
    problem.n, problem.m, problem.ms = n, m, 0
    problem.H, problem.f = H.p, f.p
    problem.A = A.p if m else NULL
    problem.bupper = upper.p if m else NULL
    problem.blower = lower.p if m else NULL
    problem.sense = <int*>cnp.PyArray_DATA(sense_array) if m else NULL
    problem.break_points, problem.nh, problem.problem_type = NULL, 0, 0
    cdef DaqpSettings settings = _defaults
    settings.primal_tol = primal_tol
    cdef DaqpResult result
    result.x, result.lam = dp(x_), (dp(lam_) if m else NULL)
    result.fval = result.soft_slack = result.solve_time = result.setup_time = 0.0
    result.exitflag = result.iter = result.nodes = 0
    with nogil:
        _quadprog(&result, &problem, &settings)
    return x_, lam_, result.exitflag


def bound_rows(q_, index_, sign_, bound_, double scale, floor_):
    cdef F1 q = f1(q_), sign = f1(sign_), bound = f1(bound_), floor = f1(floor_)
    cdef I1 index = i1(index_)
    cdef Py_ssize_t k = index.n, i
    _need(sign.n == k and bound.n == k and floor.n == k,
          "bound_rows: index, sign, bound and floor do not fit")
    h_, value_ = _new(cnp.NPY_DOUBLE, k), _new(cnp.NPY_DOUBLE, k)
    cdef double* h = dp(h_)
    cdef double* value = dp(value_)
    for i in range(k):
        value[i] = at1(sign, i) * (at1(q, ix(index, i)) - at1(bound, i))
        h[i] = scale * value[i]
        if h[i] < at1(floor, i):
            h[i] = at1(floor, i)
    return h_, value_


def bounded(x_, double bound):
    return _within(f1(x_), bound)


def plain(x_, Py_ssize_t n, double bound):
    cdef cnp.ndarray x
    if not cnp.PyArray_CheckExact(x_):
        return False
    x = <cnp.ndarray>x_
    if (cnp.PyArray_TYPE(x) != cnp.NPY_DOUBLE or cnp.PyArray_NDIM(x) != 1
            or cnp.PyArray_DIM(x, 0) != n or not cnp.PyArray_ISCARRAY_RO(x)
            or not cnp.PyArray_ISNOTSWAPPED(x)):
        return False
    return _within(f1(x_), bound)


def inside(x_, lower_, upper_):
    cdef F1 x = f1(x_), lower = f1(lower_), upper = f1(upper_)
    cdef Py_ssize_t i
    _need(lower.n == x.n and upper.n == x.n, "inside: x, lower and upper do not fit")
    for i in range(x.n):
        if not (at1(lower, i) <= at1(x, i) <= at1(upper, i)):
            return False
    return True


def daqp_rows(G_, h_, A_, b_, ids_, previous_):
    cdef F2 G = f2(G_), A = f2(A_)
    cdef F1 h = f1(h_), b = f1(b_)
    cdef I1 ids = i1(ids_), previous = i1(previous_)
    cdef Py_ssize_t k = h.n, m = b.n, n = A.n1, i, c, lo, hi, mid
    if G.n0 != k or (k and G.n1 != n) or A.n0 != m or ids.n != k:
        raise ValueError(f"daqp_rows: G {G.n0}x{G.n1}, h ({k},), A {m}x{n}, "
                         f"ids ({ids.n},) do not fit")
    rows_, upper_, lower_ = _new(cnp.NPY_DOUBLE, k + m, n), _new(cnp.NPY_DOUBLE, k + m), _new(cnp.NPY_DOUBLE, k + m)
    sense_ = _new(cnp.NPY_INT, k + m)
    cdef double* rows = dp(rows_)
    cdef double* upper = dp(upper_)
    cdef double* lower = dp(lower_)
    cdef int* sense = <int*>cnp.PyArray_DATA(sense_)
    for i in range(k):
        for c in range(n):
            rows[i * n + c] = at2(G, i, c)
        upper[i], lower[i], sense[i] = at1(h, i), -1e30, 0
        lo, hi = 0, previous.n  # previous is sorted: binary search
        while lo < hi:
            mid = (lo + hi) // 2
            if ix(previous, mid) < ix(ids, i):
                lo = mid + 1
            else:
                hi = mid
        if lo < previous.n and ix(previous, lo) == ix(ids, i):
            sense[i] = 1
    for i in range(m):
        for c in range(n):
            rows[(k + i) * n + c] = at2(A, i, c)
        upper[k + i], lower[k + i], sense[k + i] = at1(b, i), at1(b, i), 5
    return rows_, upper_, lower_, sense_


def pair_distances(d_min_, lower_, delta_, has_pairs, reach_):
    cdef Py_ssize_t count = f1(d_min_).n
    distance, exact = _new(cnp.NPY_DOUBLE, count), _new(cnp.NPY_BOOL, count)
    _pair_distances(f1(d_min_).p, f1(lower_), f1(delta_), b1(has_pairs), f1(reach_),
                    dp(distance), bp(exact), count)
    return distance, exact


cdef void _pair_distances(const double* d_min, F1 lower, F1 delta, B1 has, F1 reach,
                          double* distance, unsigned char* exact, Py_ssize_t count) noexcept nogil:
    cdef Py_ssize_t g
    for g in range(count):
        exact[g] = 0
        if not has.p[g * has.s]:
            distance[g] = at1(reach, g)
        elif d_min[g] - d_min[g] == 0.0:  # finite: measured now
            distance[g], exact[g] = d_min[g], 1
        else:
            distance[g] = at1(lower, g) - at1(delta, g)


def contacts(group_, values_, d_min_, double detection, double band):
    cdef I1 group = i1(group_)
    chosen, rank = _new(cnp.NPY_INT64, group.n), _new(cnp.NPY_INT64, group.n)
    cdef Py_ssize_t k = _contacts(group, f1(values_), f1(d_min_).p, detection, band, lp(chosen),
                                  lp(rank))
    return chosen[:k], rank[:k]


cdef Py_ssize_t _contacts(I1 group, F1 values, const double* d_min, double detection,
                          double band, int64_t* chosen, int64_t* rank) noexcept nogil:
    """The contacts (written to ``chosen``) and their ranks; returns their number."""
    cdef Py_ssize_t k = 0, i, j
    for i in range(group.n):
        if at1(values, i) < detection and at1(values, i) <= d_min[ix(group, i)] + band:
            chosen[k] = i
            rank[k] = 1
            k += 1
    for i in range(k):  # the entries are few (a tick's contacts)
        for j in range(i):
            if ix(group, chosen[j]) == ix(group, chosen[i]):
                if at1(values, chosen[j]) <= at1(values, chosen[i]):
                    rank[i] += 1
                else:
                    rank[j] += 1
    return k


def summary(measured_, values_, pair_group_, lower_, delta_, has_pairs, reach_, double detection,
            double band):
    cdef I1 measured = i1(measured_), pair_group = i1(pair_group_)
    cdef F1 values = f1(values_), lower = f1(lower_)
    cdef Py_ssize_t k = measured.n, count = lower.n, i
    group_, chosen_, rank_ = _new(cnp.NPY_INT64, k), _new(cnp.NPY_INT64, k), _new(cnp.NPY_INT64, k)
    d_min_, distance_ = _new(cnp.NPY_DOUBLE, count), _new(cnp.NPY_DOUBLE, count)
    exact_ = _new(cnp.NPY_BOOL, count)
    cdef I1 group
    group.p, group.n, group.s = lp(group_), k, 1
    for i in range(k):
        group.p[i] = ix(pair_group, ix(measured, i))
    _group_minima(group, values, dp(d_min_), count)
    _pair_distances(dp(d_min_), lower, f1(delta_), b1(has_pairs), f1(reach_), dp(distance_),
                    bp(exact_), count)
    k = _contacts(group, values, dp(d_min_), detection, band, lp(chosen_), lp(rank_))
    pairs_, distances_, groups_ = _new(cnp.NPY_INT64, k), _new(cnp.NPY_DOUBLE, k), _new(cnp.NPY_INT64, k)
    cdef int64_t* chosen = lp(chosen_)
    for i in range(k):  # the contacts' collision pairs, distances and monitored pairs
        lp(pairs_)[i] = ix(measured, chosen[i])
        dp(distances_)[i] = at1(values, chosen[i])
        lp(groups_)[i] = group.p[chosen[i]]
    return group_, d_min_, distance_, exact_, pairs_, distances_, groups_, rank_[:k]


cdef void _compose(F3 joints, int64_t j, F3 local, Py_ssize_t b, double* out) noexcept nogil:
    """``joints[j] @ local[b]`` (4x4 poses) into ``out``, row-major."""
    cdef Py_ssize_t r, c, k
    cdef double acc
    for r in range(4):
        for c in range(4):
            acc = 0.0
            for k in range(4):
                acc = acc + at3(joints, j, r, k) * at3(local, b, k, c)
            out[4 * r + c] = acc


def body_poses(joints_, body_joint_, local_):
    cdef F3 joints = f3(joints_), local = f3(local_)
    cdef I1 body_joint = i1(body_joint_)
    cdef Py_ssize_t count = body_joint.n, b
    out = _new(cnp.NPY_DOUBLE, count, 4, 4)
    cdef double* poses = dp(out)
    for b in range(count):
        _compose(joints, ix(body_joint, b), local, b, poses + 16 * b)
    return out


cdef inline (double, double) _bounds(F3 R, F2 T, F3 ends, int64_t b, double outer,
                                     double inner, double cx, double cy, double cz,
                                     double radius) noexcept nogil:
    """Lower and upper bounds of a body's core segment (world) against a solid's sphere."""
    cdef double p0[3]
    cdef double p1[3]
    cdef Py_ssize_t i
    for i in range(3):
        p0[i] = (at3(R, b, i, 0) * at3(ends, b, 0, 0) + at3(R, b, i, 1) * at3(ends, b, 0, 1)
                 + at3(R, b, i, 2) * at3(ends, b, 0, 2) + at2(T, b, i))
        p1[i] = (at3(R, b, i, 0) * at3(ends, b, 1, 0) + at3(R, b, i, 1) * at3(ends, b, 1, 1)
                 + at3(R, b, i, 2) * at3(ends, b, 1, 2) + at2(T, b, i))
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


cdef struct Looks:  # the coherence's record of the last looks (its arrays, written in place)
    I1 second, side_body
    F3 R_to
    F2 T_to
    F1 lower_to
    B1 near_to


cdef Looks _looks(second_, side_body_, rotation_ref, translation_ref, lower_ref, near_ref) except *:
    cdef Looks looks
    looks.second, looks.side_body = i1(second_), i1(side_body_)
    looks.R_to, looks.T_to = f3(rotation_ref), f2(translation_ref)
    looks.lower_to, looks.near_to = f1(lower_ref), b1(near_ref)
    return looks


cdef void _look_at(Looks* looks, int64_t g, double lower, bint near, F3 R, F2 T) noexcept nogil:
    """Record a look at monitored pair g: its bound and flag, its sides' bodies' poses."""
    cdef Py_ssize_t i, j, side
    cdef int64_t b, s
    looks.lower_to.p[g * looks.lower_to.s] = lower
    looks.near_to.p[g * looks.near_to.s] = near
    for side in range(2):  # the pair's side g, and its second side, if any
        s = g if side == 0 else ix(looks.second, g)
        if s < 0:
            continue
        b = ix(looks.side_body, s)
        for i in range(3):
            looks.T_to.p[s * looks.T_to.s0 + i * looks.T_to.s1] = at2(T, b, i)
            for j in range(3):
                looks.R_to.p[s * looks.R_to.s0 + i * looks.R_to.s1 + j * looks.R_to.s2] = \
                    at3(R, b, i, j)


def looked(pairs_, lower_, near_, second_, side_body_, rotations, translations, rotation_ref,
           translation_ref, lower_ref, near_ref):
    cdef I1 pairs = i1(pairs_)
    cdef F1 lower = f1(lower_)
    cdef B1 near = b1(near_)
    cdef F3 R = f3(rotations)
    cdef F2 T = f2(translations)
    cdef Looks looks = _looks(second_, side_body_, rotation_ref, translation_ref, lower_ref,
                              near_ref)
    cdef Py_ssize_t a
    _need(lower.n == pairs.n and near.n == pairs.n, "looked: pairs, lower, near do not fit")
    for a in range(pairs.n):
        _look_at(&looks, ix(pairs, a), at1(lower, a), near.p[a * near.s], R, T)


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


def misses(G_, h_, A_, b_, x_, double tolerance, double max_speed):
    cdef F2 G = f2(G_), A = f2(A_)
    cdef F1 h = f1(h_), b = f1(b_), x = f1(x_)
    cdef Py_ssize_t i
    cdef double acc, bound
    if not _within(x, max_speed):  # not finite or too fast
        return True
    for i in range(G.n0):
        acc = _excess(G, x, h, i)
        bound = tolerance * (1.0 + (at1(h, i) if at1(h, i) >= 0.0 else -at1(h, i)))
        if not acc <= bound:
            return True
    for i in range(A.n0):
        acc = _excess(A, x, b, i)
        bound = tolerance * (1.0 + (at1(b, i) if at1(b, i) >= 0.0 else -at1(b, i)))
        if not (acc <= bound and -acc <= bound):
            return True
    return False


cdef class Records:
    cdef object _keep  # the arrays below point into
    cdef I1 body, group
    cdef B1 is_self
    cdef F1 extent, last, delta, upper
    cdef F3 rotation_ref
    cdef F2 translation_ref

    def __init__(self, body, is_self, group, extent, Py_ssize_t groups):
        count = body.shape[0]
        arrays = (np.ascontiguousarray(body, dtype=np.int64), np.ascontiguousarray(is_self, dtype=bool),
                  np.ascontiguousarray(group, dtype=np.int64), np.ascontiguousarray(extent, dtype=float),
                  np.full(count, NAN), np.zeros(count), np.zeros(groups), np.zeros((count, 3, 3)),
                  np.zeros((count, 3)))
        self._keep = arrays
        self.body, self.is_self, self.group = i1(arrays[0]), b1(arrays[1]), i1(arrays[2])
        self.extent, self.last, self.delta = f1(arrays[3]), f1(arrays[4]), f1(arrays[5])
        self.upper, self.rotation_ref, self.translation_ref = f1(arrays[6]), f3(arrays[7]), f2(arrays[8])
        cdef Py_ssize_t k
        _need(self.is_self.n == count and self.group.n == count,
              "Records: body, is_self and group do not fit")
        for k in range(count):
            _need(0 <= ix(self.body, k) < self.extent.n and 0 <= ix(self.group, k) < groups,
                  "Records: a pair's body outside extent, or its group outside the groups")

    def skip(self, candidates_, rotations, translations, double band):
        cdef I1 candidates = i1(candidates_)
        cdef F3 R = f3(rotations)
        cdef F2 T = f2(translations)
        cdef double* last = self.last.p
        cdef double* delta = self.delta.p
        cdef double* upper = self.upper.p
        cdef Py_ssize_t count = candidates.n, k, i, n = 0
        cdef int64_t c, g
        kept_ = _new(cnp.NPY_INT64, count)
        cdef int64_t* kept = lp(kept_)
        for i in range(self.upper.n):
            upper[i] = INFINITY
        for k in range(count):  # the pairs with a record: displacement, upper bounds
            c = ix(candidates, k)
            if self.is_self.p[c] or last[c] != last[c]:
                continue
            delta[c] = _moved(R, T, ix(self.body, c), self.rotation_ref, self.translation_ref, c,
                              at1(self.extent, ix(self.body, c)))
            g = ix(self.group, c)
            if last[c] + delta[c] < upper[g]:
                upper[g] = last[c] + delta[c]
        for k in range(count):
            c = ix(candidates, k)
            if self.is_self.p[c] or last[c] != last[c] \
                    or last[c] - delta[c] <= upper[ix(self.group, c)] + band:
                kept[n] = c
                n += 1
        return kept_[:n]

    def record(self, measured_, values_, rotations, translations):
        cdef I1 measured = i1(measured_)
        cdef F1 values = f1(values_)
        cdef F3 R = f3(rotations)
        cdef F2 T = f2(translations)
        cdef Py_ssize_t k, i, j
        cdef int64_t c, b
        for k in range(measured.n):
            c = ix(measured, k)
            b = ix(self.body, c)
            self.last.p[c] = at1(values, k)
            for i in range(3):
                self.translation_ref.p[3 * c + i] = at2(T, b, i)
                for j in range(3):
                    self.rotation_ref.p[9 * c + 3 * i + j] = at3(R, b, i, j)


def due(delta_, near_, lower_, has_pairs, double margin, double detection):
    cdef F1 delta = f1(delta_), lower = f1(lower_)
    cdef B1 near = b1(near_), has = b1(has_pairs)
    cdef Py_ssize_t count = delta.n, g, n = 0
    cdef double d
    cdef bint stale
    out = _new(cnp.NPY_INT64, count)
    cdef int64_t* chosen = lp(out)
    for g in range(count):
        if not has.p[g * has.s]:
            continue
        d = at1(delta, g)
        if d != d:  # never looked at
            stale = True
        elif near.p[g * near.s]:
            stale = d > 0.5 * margin
        else:
            stale = at1(lower, g) - d <= detection
        if stale:
            chosen[n] = g
            n += 1
    return out[:n]


cdef class Lookout:
    cdef object _keep  # the arrays below point into
    cdef I1 starts, stops, body
    cdef B1 two, cand, wanted
    cdef F3 ends
    cdef F2 centres
    cdef F1 outer, inner, radii
    cdef Looks looks
    cdef Records records
    cdef double band, margin, detection
    cdef bint coherent
    cdef Py_ssize_t most  # the most collision pairs of one monitored pair
    cdef object candidates_array

    def __init__(self, starts, stops, two, broad, coherence, Records records, double band,
                 double margin, double detection, bint coherent):
        ends, body, outer, inner, centres, radii = broad
        self.starts, self.stops, self.two = i1(starts), i1(stops), b1(two)
        _need(self.stops.n == self.starts.n and self.two.n == self.starts.n,
              "Lookout: starts, stops and two do not fit")
        self.ends, self.body, self.centres = f3(ends), i1(body), f2(centres)
        self.outer, self.inner, self.radii = f1(outer), f1(inner), f1(radii)
        second, side_body, rotation_ref, translation_ref, lower_ref, near_ref = coherence
        self.looks = _looks(second, side_body, rotation_ref, translation_ref, lower_ref, near_ref)
        cdef Py_ssize_t k
        for k in range(self.looks.side_body.n):
            _need(0 <= ix(self.looks.side_body, k) < self.ends.n0,
                  "Lookout: a side's body outside the bodies")
        _need(self.looks.second.n == self.starts.n and self.looks.lower_to.n == self.starts.n
              and self.looks.near_to.n == self.starts.n
              and self.looks.R_to.n0 == self.looks.side_body.n
              and self.looks.T_to.n0 == self.looks.side_body.n,
              "Lookout: the coherence's arrays do not fit the monitored pairs and their sides")
        for k in range(self.looks.second.n):
            _need(ix(self.looks.second, k) < self.looks.side_body.n,
                  "Lookout: a second side outside the sides")
        for k in range(self.body.n):
            _need(0 <= ix(self.body, k) < self.ends.n0, "Lookout: a pair's body outside the bodies")
        self.records = records
        self.band, self.margin, self.detection, self.coherent = band, margin, detection, coherent
        cdef Py_ssize_t g, count = 0
        self.most = 0
        for g in range(self.starts.n):
            count = max(count, ix(self.stops, g))
            self.most = max(self.most, ix(self.stops, g) - ix(self.starts, g))
            _need(self.two.p[g * self.two.s] or ix(self.stops, g) <= min(
                self.body.n, self.outer.n, self.inner.n, self.radii.n, self.centres.n0),
                "Lookout: a scene pair outside the broad phase's arrays")
        self.candidates_array = np.zeros(count, dtype=bool)
        wanted = np.zeros(count, dtype=bool)
        self.cand, self.wanted = b1(self.candidates_array), b1(wanted)
        self._keep = (starts, stops, two, broad, coherence, wanted)

    @property
    def candidates(self):
        return self.candidates_array

    def look(self, due_, rotations, translations, measured_):
        cdef I1 due = i1(due_), measured = i1(measured_)
        cdef F3 R = f3(rotations)
        cdef F2 T = f2(translations)
        _need(R.n0 == self.ends.n0 and T.n0 == self.ends.n0, "Lookout.look: one pose per body")
        cdef unsigned char* wanted = self.wanted.p
        cdef unsigned char* candidates = self.cand.p
        cdef Py_ssize_t count = self.wanted.n, a, c, n_fresh = 0, start, stop
        cdef int64_t g
        cdef double lo, up, best_lower, best_up
        lows_ = _new(cnp.NPY_DOUBLE, self.most)
        cdef double* lows = dp(lows_)  # the lower bounds of a monitored pair's collision pairs
        for c in range(count):
            wanted[c] = 0
        for a in range(measured.n):
            wanted[ix(measured, a)] = 1
        for a in range(due.n):
            g = ix(due, a)
            start, stop = ix(self.starts, g), ix(self.stops, g)
            for c in range(start, stop):
                wanted[c] = candidates[c] = 0
            if self.two.p[g * self.two.s]:  # a pair of two bodies: one pair, measured
                wanted[start] = 1
                continue
            best_lower = best_up = INFINITY
            for c in range(start, stop):  # the broad phase: its bounds, its best ones
                lo, up = _bounds(R, T, self.ends, ix(self.body, c), at1(self.outer, c),
                                 at1(self.inner, c), at2(self.centres, c, 0),
                                 at2(self.centres, c, 1), at2(self.centres, c, 2),
                                 at1(self.radii, c))
                lows[c - start] = lo
                best_lower = lo if lo < best_lower else best_lower
                best_up = up if up < best_up else best_up
            if best_lower > self.detection + self.margin:  # far: recorded with its bound
                _look_at(&self.looks, g, best_lower, False, R, T)
                continue
            for c in range(start, stop):  # the candidates
                if lows[c - start] <= best_up + self.band + self.margin:
                    wanted[c] = 1
        if self.coherent:  # of the new candidates, those that their records rule out
            for a in range(due.n):
                g = ix(due, a)
                for c in range(ix(self.starts, g), ix(self.stops, g)):
                    n_fresh += wanted[c]
            fresh_ = _new(cnp.NPY_INT64, n_fresh)
            n_fresh = 0
            for a in range(due.n):
                g = ix(due, a)
                for c in range(ix(self.starts, g), ix(self.stops, g)):
                    if wanted[c]:
                        lp(fresh_)[n_fresh] = c
                        n_fresh += 1
                        wanted[c] = 0
            kept_ = self.records.skip(fresh_, rotations, translations, self.band + self.margin)
            kept = i1(kept_)
            for a in range(kept.n):
                wanted[ix(kept, a)] = 1
        return _chosen(wanted, count)

    def settle(self, due_, measured_, values_, group_, d_min_, rotations, translations):
        cdef I1 due = i1(due_), measured = i1(measured_), group = i1(group_)
        cdef F1 values = f1(values_), d_min = f1(d_min_)
        cdef F3 R = f3(rotations)
        cdef F2 T = f2(translations)
        _need(values.n == measured.n and group.n == measured.n and d_min.n == self.starts.n
              and R.n0 == self.ends.n0 and T.n0 == self.ends.n0,
              "Lookout.settle: measured, values, group, d_min and the poses do not fit")
        cdef unsigned char* candidates = self.cand.p
        keep_ = np.zeros(d_min.n, dtype=bool)
        cdef unsigned char* keep = bp(keep_)
        cdef Py_ssize_t a, c, i
        cdef int64_t g
        cdef double d
        cdef bint near
        for a in range(due.n):
            g = ix(due, a)
            d = at1(d_min, g)
            if not (d - d == 0.0):  # not measured: left as it was
                continue
            for c in range(ix(self.starts, g), ix(self.stops, g)):
                candidates[c] = 0
            near = d <= self.detection + self.margin
            keep[g] = near
            _look_at(&self.looks, g, d, near, R, T)
        for i in range(measured.n):  # a near pair keeps those within the margin of its nearest
            g = ix(group, i)
            if keep[g] and at1(values, i) <= at1(d_min, g) + self.band + self.margin:
                candidates[ix(measured, i)] = 1
        return _chosen(candidates, self.cand.n)


cdef cnp.ndarray _chosen(const unsigned char* mask, Py_ssize_t count):
    """The indices (increasing) of the set entries of a mask."""
    cdef Py_ssize_t c, n = 0
    for c in range(count):
        n += mask[c]
    out = _new(cnp.NPY_INT64, n)
    cdef int64_t* chosen = lp(out)
    n = 0
    for c in range(count):
        if mask[c]:
            chosen[n] = c
            n += 1
    return out


# -- the service's wire ------------------------------------------------------------------------

cdef bint _LITTLE = sys.byteorder == "little"


def to_wire(tuple parts):
    if not _LITTLE:
        from dampath.kernels import reference
        return reference.to_wire(parts)
    cdef list items = []
    cdef Py_ssize_t size = 0, i
    cdef object part
    cdef cnp.ndarray x
    for part in parts:  # what each part is, and the bytes in all
        if PyBytes_CheckExact(part):
            size += PyBytes_GET_SIZE(part)
        elif PyFloat_Check(part):
            size += 8
        else:
            if not (cnp.PyArray_Check(part) and cnp.PyArray_ISCARRAY_RO(<cnp.ndarray>part)
                    and cnp.PyArray_ISNOTSWAPPED(<cnp.ndarray>part)
                    and (cnp.PyArray_TYPE(<cnp.ndarray>part) == cnp.NPY_DOUBLE
                         or cnp.PyArray_TYPE(<cnp.ndarray>part) == cnp.NPY_INT64)):
                integer = np.asarray(part).dtype.kind in "iub"  # then int64, else float64
                part = np.ascontiguousarray(part, np.int64 if integer else np.float64)
            size += cnp.PyArray_NBYTES(<cnp.ndarray>part)
        items.append(part)
    out = PyBytes_FromStringAndSize(NULL, size)
    cdef char* at = PyBytes_AS_STRING(out)
    cdef double value
    for part in items:
        if PyBytes_CheckExact(part):
            memcpy(at, PyBytes_AS_STRING(part), PyBytes_GET_SIZE(part))
            at += PyBytes_GET_SIZE(part)
        elif PyFloat_Check(part):
            value = PyFloat_AS_DOUBLE(part)
            memcpy(at, &value, 8)
            at += 8
        else:
            x = <cnp.ndarray>part
            memcpy(at, cnp.PyArray_DATA(x), cnp.PyArray_NBYTES(x))
            at += cnp.PyArray_NBYTES(x)
    return out


ctypedef struct ReplyHead:  # a step reply's 32 bytes (dampath.protocol.REPLY_HEAD)
    unsigned char kind, version
    unsigned short status
    unsigned int n
    unsigned long long ident
    unsigned int a, k, t, m


cdef inline cnp.ndarray _read(const char** at, int kind, Py_ssize_t count):
    """A fresh array of ``count`` 8-byte items from ``at``, which moves past them."""
    cdef cnp.ndarray out = _new(kind, count)
    memcpy(cnp.PyArray_DATA(out), at[0], 8 * count)
    at[0] += 8 * count
    return out


def read_reply(bytes payload, int version, tuple timings, tuple statuses):
    if not _LITTLE:
        from dampath.kernels import reference
        return reference.read_reply(payload, version, timings, statuses)
    cdef Py_ssize_t size = PyBytes_GET_SIZE(payload), i
    cdef ReplyHead head
    if size < <Py_ssize_t>sizeof(ReplyHead):
        return None
    cdef const char* at = PyBytes_AS_STRING(payload)
    memcpy(&head, at, sizeof(ReplyHead))
    cdef Py_ssize_t floats = <Py_ssize_t>head.n + head.a + head.k + head.t + 1 + head.m
    cdef Py_ssize_t end = sizeof(ReplyHead) + 8 * (floats + <Py_ssize_t>head.a + head.k)
    if (head.version != version or head.m != len(timings) or head.status >= len(statuses)
            or size < end):
        return None
    try:
        names = tuple(payload[end:].decode().split("\0")[:-1])
    except UnicodeDecodeError:
        return None
    if len(names) != head.a:
        return None
    at += sizeof(ReplyHead)
    qdot = _read(&at, cnp.NPY_DOUBLE, head.n)
    multipliers = _read(&at, cnp.NPY_DOUBLE, head.a)
    duals = _read(&at, cnp.NPY_DOUBLE, head.k)
    task_duals = _read(&at, cnp.NPY_DOUBLE, head.t)
    cdef double value
    memcpy(&value, at, 8)
    residual = value
    times = {}
    for i in range(head.m):
        at += 8
        memcpy(&value, at, 8)
        times[timings[i]] = value
    at += 8
    active = _read(&at, cnp.NPY_INT64, head.a)
    row_ids = _read(&at, cnp.NPY_INT64, head.k)
    fields = (qdot, active, names, multipliers, statuses[head.status], residual, None, duals,
              task_duals, times, row_ids)
    return head.ident, fields


ctypedef struct StepHead:  # a step frame's 16 bytes (dampath.protocol.STEP_HEAD)
    unsigned char kind, version
    unsigned short flags
    unsigned int n
    unsigned long long ident


def read_step(bytes payload, int version, Py_ssize_t n):
    if not _LITTLE:
        from dampath.kernels import reference
        return reference.read_step(payload, version, n)
    cdef StepHead head
    cdef Py_ssize_t size = PyBytes_GET_SIZE(payload)
    if size < <Py_ssize_t>sizeof(StepHead):
        return None
    cdef const char* at = PyBytes_AS_STRING(payload)
    memcpy(&head, at, sizeof(StepHead))
    cdef bint flagged = head.flags == 1
    if (head.version != version or head.flags > 1 or head.n != n
            or size != <Py_ssize_t>sizeof(StepHead) + 8 * (n + 7 + 16 * flagged)):
        return None
    at += sizeof(StepHead)
    q = _read(&at, cnp.NPY_DOUBLE, n)
    xdot_d = _read(&at, cnp.NPY_DOUBLE, 6)
    cdef double dt
    memcpy(&dt, at, 8)
    at += 8
    cdef cnp.ndarray target
    if not flagged:
        return head.ident, q, xdot_d, dt, None
    target = _new(cnp.NPY_DOUBLE, 4, 4)
    memcpy(cnp.PyArray_DATA(target), at, 128)
    return head.ident, q, xdot_d, dt, target
