"""KeptByIdentity: one value per object, by identity, kept while among the last used."""

from __future__ import annotations

import numpy as np

from dampath.kept import KeptByIdentity


def test_a_value_is_made_once_per_object_by_identity_and_the_oldest_goes_first():
    made = []
    kept = KeptByIdentity(lambda a, b: made.append((a, b)) or len(made), size=2)
    x, y, z = np.zeros(3), np.zeros(3), np.ones(3)  # x and y equal, not the same
    assert kept(x, z) == 1 and kept(x, z) == 1 and len(made) == 1
    assert kept(y, z) == 2  # an equal array is another object
    assert kept(x, z) == 1  # x used last: y's entry is now the oldest
    assert kept(z, x) == 3  # the order counts; y's entry goes
    assert kept(x, z) == 1 and kept(y, z) == 4 and len(made) == 4
