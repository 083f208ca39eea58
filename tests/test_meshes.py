"""Triangle meshes of the model's own geometry: capsules and boxes on their surfaces,
refinement, the scene's parts wound outwards."""

from __future__ import annotations

import coal
import numpy as np
import pytest

from dampath.meshes import part_meshes, refine, shape_mesh


def test_capsule_mesh_lies_on_the_capsule_surface():
    mesh = shape_mesh(coal.Capsule(0.05, 0.4), segments=24)
    v = mesh.vertices
    nearest_axis_z = np.clip(v[:, 2], -0.2, 0.2)
    distance = np.linalg.norm(v - np.c_[np.zeros((len(v), 2)), nearest_axis_z], axis=1)
    assert np.allclose(distance, 0.05, atol=1e-12)
    assert v[:, 2].min() == pytest.approx(-0.25) and v[:, 2].max() == pytest.approx(0.25)


def test_box_mesh_encloses_the_box_volume():
    mesh = shape_mesh(coal.Box(0.2, 0.4, 0.6))
    a, b, c = np.moveaxis(mesh.triangles(), 1, 0)
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0  # divergence theorem
    assert abs(volume) == pytest.approx(0.2 * 0.4 * 0.6)


def test_refine_keeps_the_surface_and_bounds_the_edges(rng):
    triangles = rng.uniform(-2.0, 2.0, (20, 3, 3))
    pieces = refine(triangles, 0.25)

    def area(t):
        return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)

    assert area(pieces).sum() == pytest.approx(area(triangles).sum(), rel=1e-12)
    edges = np.linalg.norm(pieces - np.roll(pieces, -1, axis=1), axis=2)
    assert edges.max() <= 0.25 and len(pieces) > 20


def test_scene_meshes_are_every_part_wound_outwards(scene):
    meshes = part_meshes(scene)
    assert list(meshes) == scene.part_names
    for part in scene.parts:
        centres = np.concatenate([np.tile(s.centre, (len(s.triangles), 1)) for s in part.solids])
        a, b, c = np.moveaxis(meshes[part.name].triangles(), 1, 0)
        outward = np.einsum("ij,ij->i", np.cross(b - a, c - a), (a + b + c) / 3 - centres)
        assert np.all(outward > 0.0), part.name
