"""Import of defective meshes: many bodies, holes, flipped normals, fragments, decimation,
open handle holes in the collision parts, and V-HACD scratch folders."""

import os

import numpy as np
import pybullet as p
import pytest
import trimesh

from surfgrasp.objects import collision as col
from surfgrasp.objects.collision import points_in_parts
from surfgrasp.objects.defects import HANDLE_HOLE_X_M, HANDLE_HOLE_Z_M, holey_mug, many_bodies_mug
from surfgrasp.objects.external import load_external
from surfgrasp.objects.import_config import ImportConfig, RepairConfig
from surfgrasp.objects.repair import ImportReport, repair_mesh

HOLE = np.array([[x, 0.0, z] for x in (0.045, 0.05, 0.054) for z in (0.045, 0.05, 0.055)])
CAVITY = np.array([[0.0, 0.0, z] for z in (0.02, 0.05, 0.09)])


@pytest.fixture(scope="module")
def many_bodies(tmp_path_factory):
    path = tmp_path_factory.mktemp("m") / "many.obj"
    many_bodies_mug(200).export(path)
    return load_external(path)


@pytest.fixture(scope="module")
def holey(tmp_path_factory):
    path = tmp_path_factory.mktemp("h") / "holey.stl"
    holey_mug(50_000).export(path)
    return load_external(path)


def test_200_bodies_are_merged_into_one_watertight_solid(many_bodies):
    o = many_bodies
    assert o.import_report["bodies_in"] == 200
    assert o.mesh.is_watertight and o.mesh.body_count == 1 and o.mesh.volume > 0
    assert "manifold_union(200 bodies)" in o.repairs
    assert sum(r.startswith("invert(") for r in o.repairs) == 40  # a fifth were wound inside out
    assert not any("voxel" in r or "meshfix" in r for r in o.repairs)  # closed bodies need neither
    assert not o.mesh.contains(HOLE).any() and not o.mesh.contains(CAVITY).any()
    assert 3 < len(o.collision_parts) <= ImportConfig().collision.max_parts
    assert o.import_report["collision"]["parts"] == len(o.collision_parts)
    assert set(o.import_report["times_s"]) >= {"read", "union", "decompose", "total"}


def test_holes_and_flipped_normals_are_closed_without_a_voxel_remesh(holey):
    o = holey
    assert o.import_report["faces_in"] > 45_000
    assert o.mesh.is_watertight and o.mesh.body_count == 1 and o.mesh.volume > 0
    assert any(r.startswith("decimate(") for r in o.repairs)
    assert len(o.mesh.faces) <= RepairConfig().max_faces * 1.05  # closing adds a few cap faces
    assert any(r.startswith("meshfix(") for r in o.repairs)  # the inconsistently wound cup
    assert any(r.startswith("cap_boundary_loops(") for r in o.repairs)  # the open handle tube
    assert not any("voxel" in r for r in o.repairs)
    assert not o.mesh.contains(HOLE).any() and not o.mesh.contains(CAVITY).any()
    assert o.mesh.contains(np.array([[0.038, 0.0, 0.05], [0.0, 0.0, 0.004]])).all()  # wall, floor


@pytest.mark.sim
@pytest.mark.parametrize("fixture", ["many_bodies", "holey"])
def test_rod_through_the_handle_hole_touches_nothing(fixture, request):
    o = request.getfixturevalue(fixture)
    assert not points_in_parts(o.collision_parts, HOLE).any()
    cid = p.connect(p.DIRECT)
    try:
        shapes = [
            p.createCollisionShape(p.GEOM_MESH, vertices=part.vertices.tolist(), physicsClientId=cid)
            for part in o.collision_parts
        ]
        obj = p.createMultiBody(
            0,
            baseCollisionShapeIndex=shapes[0],
            physicsClientId=cid,
            linkMasses=[0] * (len(shapes) - 1),
            linkCollisionShapeIndices=shapes[1:],
            linkVisualShapeIndices=[-1] * (len(shapes) - 1),
            linkPositions=[[0, 0, 0]] * (len(shapes) - 1),
            linkOrientations=[[0, 0, 0, 1]] * (len(shapes) - 1),
            linkInertialFramePositions=[[0, 0, 0]] * (len(shapes) - 1),
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * (len(shapes) - 1),
            linkParentIndices=[0] * (len(shapes) - 1),
            linkJointTypes=[p.JOINT_FIXED] * (len(shapes) - 1),
            linkJointAxis=[[0, 0, 1]] * (len(shapes) - 1),
        )
        rod = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.002, height=0.2, physicsClientId=cid)
        along_y = p.getQuaternionFromEuler([np.pi / 2, 0, 0])

        def contacts(x: float, z: float) -> int:
            body = p.createMultiBody(
                0, rod, basePosition=[x, 0.0, z], baseOrientation=along_y, physicsClientId=cid
            )
            n = len(p.getClosestPoints(body, obj, 0.0, physicsClientId=cid))
            p.removeBody(body, physicsClientId=cid)
            return n

        assert contacts(HANDLE_HOLE_X_M, HANDLE_HOLE_Z_M) == 0  # through the hole
        assert contacts(0.0, HANDLE_HOLE_Z_M) > 0  # control: through the cup's walls
        assert contacts(0.065, HANDLE_HOLE_Z_M) > 0  # control: through the handle itself
    finally:
        p.disconnect(cid)


def _report_of(mesh, cfg=None):
    report = ImportReport()
    return repair_mesh(mesh, "mesh.obj", cfg or RepairConfig(), report), report


def test_small_fragments_are_dropped_and_separate_objects_rejected():
    big = trimesh.creation.box((0.05, 0.05, 0.05))
    crumb = trimesh.creation.box((0.002, 0.002, 0.002)).apply_translation([0.2, 0.0, 0.0])
    solid, report = _report_of(trimesh.util.concatenate([big, crumb]))
    assert np.isclose(solid.volume, big.volume) and any(
        r.startswith("drop_fragments(1 of 2") for r in report.repairs
    )
    other = trimesh.creation.box((0.05, 0.05, 0.05)).apply_translation([0.2, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"mesh.obj: 2 separate solids.*one object per file"):
        _report_of(trimesh.util.concatenate([big, other]))


def test_inner_and_overlapping_bodies_vanish_in_the_union():
    outer = trimesh.creation.box((0.05, 0.05, 0.05))
    inner = trimesh.creation.box((0.01, 0.01, 0.01))
    inner.invert()
    side = trimesh.creation.box((0.05, 0.05, 0.05)).apply_translation([0.04, 0.0, 0.0])
    solid, report = _report_of(trimesh.util.concatenate([outer, inner, side]))
    assert solid.body_count == 1 and np.isclose(solid.volume, 0.09 * 0.05 * 0.05, rtol=1e-4)
    assert "invert(body 1)" in report.repairs and "manifold_union(3 bodies)" in report.repairs


def test_touching_solids_need_the_last_resort_remesh():
    """Two tetrahedra sharing only an edge: the union leaves two solids; only a voxel
    remesh joins them, and it is refused when remeshing is not allowed."""
    v = np.array([[0, 0, 0], [0, 0, 0.05], [0.05, 0, 0], [0, 0.05, 0], [-0.05, 0, 0], [0, -0.05, 0]], float)
    f = np.array([[1, 3, 2], [1, 2, 4], [1, 4, 3], [2, 3, 4], [1, 5, 2], [1, 2, 6], [1, 6, 5], [2, 5, 6]]) - 1
    bowtie = trimesh.Trimesh(v, f, process=False)
    with pytest.raises(ValueError, match="2 separate solids"):
        _report_of(bowtie, RepairConfig(allow_remesh=False))
    solid, report = _report_of(bowtie, RepairConfig(voxels_per_extent=48))
    assert any(r.startswith("voxel_remesh(touching solids") for r in report.repairs)
    assert solid.is_watertight and solid.body_count == 1 and solid.volume > 0


def test_solids_apart_are_not_joined_by_the_remesh_nor_dropped():
    """A part that floats 1.6 cm above the body (YCB's Windex scan: its spray head, 12% of the
    volume, the neck not scanned): no voxel bridges it, so the mesh is several objects and is
    rejected, where the remesh's largest piece used to pass for the whole object."""
    body = trimesh.creation.box((0.06, 0.06, 0.19)).apply_translation([0.0, 0.0, 0.095])
    head = trimesh.creation.box((0.03, 0.03, 0.064)).apply_translation([0.0, 0.0, 0.237])
    with pytest.raises(ValueError, match="2 separate solids after repair"):
        _report_of(trimesh.util.concatenate([body, head]))


def test_decimation_respects_the_face_limit():
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=0.05)  # 20480 faces
    solid, report = _report_of(sphere, RepairConfig(max_faces=2000))
    assert len(solid.faces) <= 2000 and solid.is_watertight
    assert report.repairs == [f"decimate(20480->{len(solid.faces)} faces)"]
    assert np.isclose(solid.volume, sphere.volume, rtol=0.02)


def test_textured_glb_imports(tmp_path):
    box = trimesh.creation.box((0.04, 0.06, 0.08))
    uv = np.random.default_rng(0).random((len(box.vertices), 2))
    box.visual = trimesh.visual.TextureVisuals(uv=uv, image=None)
    path = tmp_path / "box.glb"
    box.export(path)
    o = load_external(path)
    assert np.allclose(sorted(o.mesh.extents), [0.04, 0.06, 0.08]) and o.mesh.is_watertight


def test_scratch_folders_of_dead_processes_are_removed(tmp_path, monkeypatch):
    dead = tmp_path / f"{col.SCRATCH_PREFIX}999999999"
    alive = tmp_path / f"{col.SCRATCH_PREFIX}{os.getpid()}"
    legacy_old, legacy_new = (
        tmp_path / f"{col.SCRATCH_PREFIX}ab3k_x9q",
        tmp_path / f"{col.SCRATCH_PREFIX}zz1yq",
    )
    for d in (dead, alive, legacy_old, legacy_new):
        (d / "sub").mkdir(parents=True)
    os.utime(legacy_old, (0, 0))
    removed = col.remove_stale_scratch(tmp_path)
    assert sorted(removed) == sorted([dead, legacy_old])
    assert alive.is_dir() and legacy_new.is_dir()


def test_vhacd_leaves_no_folder_behind(tmp_path, monkeypatch):
    monkeypatch.setattr(col.tempfile, "tempdir", str(tmp_path))
    monkeypatch.setattr(col, "_ROOT", [])
    (tmp_path / f"{col.SCRATCH_PREFIX}999999999").mkdir()  # a crashed process's
    parts = col.convex_decompose(
        trimesh.creation.box((0.05, 0.05, 0.05)), col.DecompositionConfig(vhacd_resolution=20_000)
    )
    assert len(parts) >= 1
    assert list(tmp_path.glob(f"{col.SCRATCH_PREFIX}*")) == []  # the stale one, the call's own too


def test_unknown_decomposition_method_is_named():
    with pytest.raises(ValueError, match="'hull'.*vhacd"):
        col.convex_decompose(trimesh.creation.box(), col.DecompositionConfig(method="hull"))
