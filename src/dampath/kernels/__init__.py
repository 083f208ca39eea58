"""The tick's numeric kernels: the joints' poses, point, contact and frame rows, the terms
of eq. (17), the coherence bound, the broad phase's looks, the summary of a measurement,
the limits' rows, DAQP's rows and DAQP itself, the working set's KKT solve, the checks of
inputs and answers, the bytes of the service's step frames: every per-tick loop and every
small array operation a tick makes, so that a tick is a few dozen calls into compiled code.

``NATIVE`` says which implementation runs: the compiled one (``_native``, built with the
package) or the numpy reference (``reference``), which is the specification the native one
is tested against. ``DAMPATH_KERNELS=reference`` forces the reference.
"""

from __future__ import annotations

import os
import warnings

from dampath.kernels import reference

try:
    if os.environ.get("DAMPATH_KERNELS") == "reference":
        raise ImportError("DAMPATH_KERNELS=reference")
    from dampath.kernels import _native as implementation
except ImportError as exc:  # the extension was not built: correct, but slower
    if os.environ.get("DAMPATH_KERNELS") != "reference":
        warnings.warn(f"dampath: native kernels unavailable ({exc}); using numpy", stacklevel=2)
    implementation = reference

NATIVE = implementation is not reference
point_rows = implementation.point_rows
pair_rows = implementation.pair_rows
manipulability = implementation.manipulability
potential = implementation.potential
displacement = implementation.displacement
due = implementation.due
misses = implementation.misses
pose_fault = implementation.pose_fault
looked = implementation.looked
Records = implementation.Records
Lookout = implementation.Lookout
group_minima = implementation.group_minima
summary = implementation.summary
body_poses = implementation.body_poses
finite = implementation.finite
bounded = implementation.bounded
plain = implementation.plain
inside = implementation.inside
bound_rows = implementation.bound_rows
daqp_solve = implementation.daqp_solve
equality = implementation.equality
violations = implementation.violations
homogeneous = implementation.homogeneous
pose_error = implementation.pose_error
pose_task = implementation.pose_task
log3 = implementation.log3
above = implementation.above
residual_norm = implementation.residual_norm
frame_jacobian = implementation.frame_jacobian
stack_rows = implementation.stack_rows
distance_rows = implementation.distance_rows
daqp_rows = implementation.daqp_rows
to_wire = implementation.to_wire
read_reply = implementation.read_reply
read_step = implementation.read_step

__all__ = [
    "NATIVE",
    "Lookout",
    "Records",
    "above",
    "body_poses",
    "bound_rows",
    "bounded",
    "daqp_rows",
    "daqp_solve",
    "displacement",
    "distance_rows",
    "due",
    "equality",
    "finite",
    "frame_jacobian",
    "group_minima",
    "homogeneous",
    "inside",
    "log3",
    "looked",
    "manipulability",
    "misses",
    "pair_rows",
    "plain",
    "point_rows",
    "pose_fault",
    "pose_error",
    "pose_task",
    "potential",
    "read_reply",
    "read_step",
    "reference",
    "residual_norm",
    "stack_rows",
    "summary",
    "to_wire",
    "violations",
]
