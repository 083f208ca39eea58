# distutils: language = c++
# cython: language_level=3, boundscheck=False, wraparound=False
"""coal reached from C++ (``_coal_core.hpp``): the narrow phase's distances and witnesses
with no Python between the pairs. Import :mod:`coal` first: it loads the coal library this
module was built against."""

import numpy as np

cimport numpy as cnp

cnp.import_array()

cdef extern from "coal/config.hh":
    const char* COAL_VERSION

cdef extern from "_coal_core.hpp" namespace "dampath":
    cdef cppclass CoalPairs:
        int add_sphere(double) except +
        int add_capsule(double, double) except +
        int add_box(double, double, double) except +
        int add_cylinder(double, double) except +
        int add_convex(const double*, int, const long*, int) except +
        void add_pair(int, int, double) except +
        int size()
        int pairs()
        void measure(const double*, int, const long*, int, double*) except +
        void witnesses(const long*, int, double*, double*, double*) except +

#: The coal version this module was compiled against.
BUILT_WITH = COAL_VERSION.decode()


cdef class Pairs:
    """Shapes (spheres, capsules, boxes, cylinders, convex polyhedra; SI units, full lengths
    as coal takes them) and pairs of them, measured by coal."""

    cdef CoalPairs core

    def sphere(self, double radius) -> int:
        return self.core.add_sphere(radius)

    def capsule(self, double radius, double length) -> int:
        return self.core.add_capsule(radius, length)

    def box(self, double x, double y, double z) -> int:
        return self.core.add_box(x, y, z)

    def cylinder(self, double radius, double length) -> int:
        return self.core.add_cylinder(radius, length)

    def convex(self, const double[:, ::1] points, const long[:, ::1] triangles) -> int:
        if points.shape[0] < 4 or triangles.shape[0] < 4 or points.shape[1] != 3 \
                or triangles.shape[1] != 3:
            raise ValueError("a convex polyhedron needs at least 4 points (k, 3) and 4 "
                             f"triangles (t, 3), got {points.shape[0]} and {triangles.shape[0]}")
        return self.core.add_convex(&points[0, 0], points.shape[0], &triangles[0, 0],
                                    triangles.shape[0])

    def pair(self, int first, int second, double gjk_tolerance) -> None:
        self.core.add_pair(first, second, gjk_tolerance)

    def measure(self, poses, pairs):
        """Distances (k,) of ``pairs`` (int64 (k,)) with the first shapes at ``poses``
        (B, 4, 4), both C-ordered (arrays by pointer: a memoryview costs ~120 ns)."""
        cdef cnp.ndarray P = _checked(poses, cnp.NPY_DOUBLE, 3)
        cdef cnp.ndarray I = _checked(pairs, cnp.NPY_INT64, 1)
        if cnp.PyArray_DIM(P, 1) != 4 or cnp.PyArray_DIM(P, 2) != 4:
            raise ValueError(f"poses must be (B, 4, 4), got {poses.shape}")
        cdef Py_ssize_t k = cnp.PyArray_DIM(I, 0)
        out = np.empty(k)
        if k:
            self.core.measure(<double*>cnp.PyArray_DATA(P), cnp.PyArray_DIM(P, 0),
                              <long*>cnp.PyArray_DATA(I), k,
                              <double*>cnp.PyArray_DATA(<cnp.ndarray>out))
        return out

    def witnesses(self, pairs):
        """Of measured ``pairs`` (int64 (k,), C-ordered): the nearest points on the first
        shapes (k, 3), those on the second (the first plus distance times normal) (k, 3)
        and the normals (k, 3)."""
        cdef cnp.ndarray I = _checked(pairs, cnp.NPY_INT64, 1)
        cdef Py_ssize_t k = cnp.PyArray_DIM(I, 0)
        point, other, normal = np.empty((k, 3)), np.empty((k, 3)), np.empty((k, 3))
        if k:
            self.core.witnesses(<long*>cnp.PyArray_DATA(I), k,
                                <double*>cnp.PyArray_DATA(<cnp.ndarray>point),
                                <double*>cnp.PyArray_DATA(<cnp.ndarray>other),
                                <double*>cnp.PyArray_DATA(<cnp.ndarray>normal))
        return point, other, normal


cdef cnp.ndarray _checked(object a, int kind, int ndim):
    """``a`` as a C-ordered array of type ``kind`` with ``ndim`` dimensions, or TypeError."""
    if not cnp.PyArray_Check(a) or cnp.PyArray_TYPE(<cnp.ndarray>a) != kind \
            or cnp.PyArray_NDIM(<cnp.ndarray>a) != ndim \
            or not cnp.PyArray_IS_C_CONTIGUOUS(<cnp.ndarray>a):
        raise TypeError(f"a C-ordered {ndim}-d array of {np.dtype(cnp.PyArray_DescrFromType(kind))}"
                        f" is needed, got {type(a).__name__} {getattr(a, 'dtype', '')} "
                        f"{getattr(a, 'shape', '')}")
    return <cnp.ndarray>a
