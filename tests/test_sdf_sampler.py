import numpy as np
import pytest
import trimesh

from surfgrasp.sdf.sampler import MeshSdf, SampleSpec, sample_sdf


def box_sdf(points: np.ndarray, half: np.ndarray) -> np.ndarray:
    q = np.abs(points) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


@pytest.fixture
def queries() -> np.ndarray:
    return np.random.default_rng(0).uniform(-0.12, 0.12, size=(20000, 3))


def test_sphere_matches_analytic_sdf(queries):
    radius = 0.05
    mesh = trimesh.creation.icosphere(subdivisions=6, radius=radius)
    err = np.abs(MeshSdf(mesh)(queries) - (np.linalg.norm(queries, axis=1) - radius))
    assert err.max() < 1e-4


def test_box_matches_analytic_sdf(queries):
    extents = np.array([0.06, 0.1, 0.16])
    mesh = trimesh.creation.box(extents)
    err = np.abs(MeshSdf(mesh)(queries) - box_sdf(queries, extents / 2))
    assert err.max() < 1e-4


def test_refuses_open_meshes():
    open_mesh = trimesh.creation.box([0.1, 0.1, 0.1])
    open_mesh.update_faces(np.arange(len(open_mesh.faces) - 2))
    with pytest.raises(ValueError, match="not watertight"):
        MeshSdf(open_mesh)
    with pytest.raises(ValueError, match="no faces"):
        MeshSdf(trimesh.Trimesh())


SPEC = SampleSpec(
    num_samples=20000,
    near_fraction=0.94,
    variance=0.0025,
    variance_scale=1.0,
    uniform_padding=0.1,
    num_surface_points=3000,
    sign_rays=3,
)


def test_sample_layout_and_determinism():
    mesh = trimesh.creation.annulus(0.03, 0.04, 0.1)
    a = sample_sdf(mesh, SPEC, np.random.default_rng(1))
    b = sample_sdf(mesh, SPEC, np.random.default_rng(1))
    assert a.points.shape == (20000, 3) and a.points.dtype == np.float32
    assert a.sdf.shape == (20000,) and a.surface_normals.shape == (3000, 3)
    for key, value in a.arrays().items():
        np.testing.assert_array_equal(value, b.arrays()[key])
    np.testing.assert_allclose(np.linalg.norm(a.surface_normals, axis=1), 1.0, atol=1e-5)
    near = np.abs(a.sdf[: int(0.94 * 20000)])
    assert np.median(near) < 0.1 * float(a.norm_scale)  # near samples hug the surface
    assert (a.sdf < 0).mean() > 0.1  # the wall's inside is sampled


def test_surface_points_have_zero_distance():
    mesh = trimesh.creation.box([0.05, 0.07, 0.09])
    s = sample_sdf(mesh, SPEC, np.random.default_rng(2))
    assert np.abs(MeshSdf(mesh)(s.surface_points)).max() < 1e-6
