# distutils: language = c++
# cython: language_level=3, boundscheck=False, wraparound=False
"""coal reached from C++ (``_coal_core.hpp``): the narrow phase's distances and witnesses
with no Python between the pairs. Import :mod:`coal` first: it loads the coal library this
module was built against."""

import numpy as np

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

    def measure(self, const double[:, :, ::1] poses, const long[::1] pairs):
        """Distances (k,) of ``pairs`` with the first shapes at ``poses`` (B, 4, 4)."""
        out = np.empty(pairs.shape[0])
        cdef double[::1] view = out
        if pairs.shape[0]:
            self.core.measure(&poses[0, 0, 0], poses.shape[0], &pairs[0], pairs.shape[0],
                              &view[0])
        return out

    def witnesses(self, const long[::1] pairs):
        """Of measured ``pairs``: the nearest points on the first shapes (k, 3), those on the
        second (the first plus distance times normal) (k, 3) and the normals (k, 3)."""
        k = pairs.shape[0]
        point, other, normal = np.empty((k, 3)), np.empty((k, 3)), np.empty((k, 3))
        cdef double[:, ::1] p = point, o = other, n = normal
        if k:
            self.core.witnesses(&pairs[0], k, &p[0, 0], &o[0, 0], &n[0, 0])
        return point, other, normal
