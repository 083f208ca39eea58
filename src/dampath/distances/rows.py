"""Rows dd/dq of contacts: how each measured distance changes with the joint velocities.

For a contact between a robot body and a fixed solid, with witness point p_body on the body
and unit normal n from the body towards the solid,

    dd/dq = -n^T J_body(p_body)                        (1/m per unit joint velocity)

and between two robot bodies (the payload against a link) the other side moves too:

    dd/dq =  n^T (J_other(p_other) - J_body(p_body)),

``J(p)`` the 3 x n world Jacobian of the point p fixed to its body
(:meth:`dampath.state.TickState.point_jacobians`).
"""

from __future__ import annotations

import numpy as np

from dampath import kernels
from dampath.state import TickState


def contact_rows(
    state: TickState,
    body_joint: np.ndarray,
    other_joint: np.ndarray,
    pairs: np.ndarray,
    body_points: np.ndarray,
    other_points: np.ndarray,
    normals: np.ndarray,
) -> np.ndarray:
    """dd/dq (k, n) of k contacts, the collision pairs ``pairs`` (the joints of their sides
    in the tables ``body_joint`` and ``other_joint``), ``n^T (J_other(p_other) -
    J_body(p_body))``: a fixed solid's joint is 0 (the world), which no joint velocity
    moves, so its term is zero."""
    return kernels.pair_rows(  # arrays of int64 and float64, any strides
        state.J, state.support, body_joint, other_joint, pairs, body_points, other_points, normals
    )
