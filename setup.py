"""Builds dampath's compiled modules. Everything else is in pyproject.toml.

- ``dampath.kernels._native``: the tick's numeric kernels (Cython). Without it the package
  runs on the numpy reference kernels (slower; ``dampath.kernels.NATIVE`` is False).
- ``dampath.distances._coal``: the narrow phase reached from C++ (Cython, C++17), built only
  where the coal wheel is installed in the environment that builds (``pip install
  --no-build-isolation``, as ``make`` does) and Eigen's headers are found (the ``native``
  extra). Without it the narrow phase goes through Pinocchio's ``computeDistances``.

Both are optional: a module that cannot be built is left out, and the package still
installs.
"""

import importlib.util
from pathlib import Path

import numpy
from Cython.Build import cythonize
from setuptools import Extension, setup


def coal_extension() -> Extension | None:
    """The C++ narrow phase, compiled against the installed coal, or None. coal is found,
    not imported (an isolated build may see it without numpy, which it needs to import)."""
    try:
        spec = importlib.util.find_spec("coal")
    except (ImportError, ValueError):
        return None
    if spec is None or spec.origin is None:
        return None
    prefix = Path(spec.origin).resolve().parents[4]  # cmeel.prefix/lib/pythonX/site-packages
    include, library = prefix / "include", prefix / "lib"
    if not (include / "coal" / "distance.h").exists() or not (library / "libcoal.so").exists():
        return None
    eigen = include / "eigen3"
    if not (eigen / "Eigen" / "Core").exists():
        return None
    return Extension(
        "dampath.distances._coal",
        ["src/dampath/distances/_coal.pyx"],
        include_dirs=[str(include), str(eigen), "src/dampath/distances", numpy.get_include()],
        define_macros=[("NPY_NO_DEPRECATED_API", "NPY_1_7_API_VERSION")],
        library_dirs=[str(library)],
        runtime_library_dirs=[str(library)],
        libraries=["coal"],
        language="c++",
        extra_compile_args=["-O3", "-std=c++17", "-DNDEBUG", "-w"],
        optional=True,
    )


kernels = Extension(
    "dampath.kernels._native",
    ["src/dampath/kernels/_native.pyx"],
    include_dirs=[numpy.get_include()],  # the kernels reach arrays through numpy's C API
    define_macros=[("NPY_NO_DEPRECATED_API", "NPY_1_7_API_VERSION")],
    extra_compile_args=["-O3"],
    optional=True,
)
modules = [kernels] + [m for m in [coal_extension()] if m is not None]
setup(ext_modules=cythonize(modules, language_level=3))
