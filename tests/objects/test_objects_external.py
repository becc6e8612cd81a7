"""External mesh import, error reporting, and atomic / validated object folders."""

import json
import os

import numpy as np
import pybullet_data
import pytest
import trimesh

import surfgrasp.objects.io as objio
from surfgrasp.objects.collision import points_in_parts
from surfgrasp.objects.external import load_external
from surfgrasp.objects.import_config import DecompositionConfig, ImportConfig, RepairConfig
from surfgrasp.objects.io import read_object, write_object
from surfgrasp.objects.registry import generate_object

PYBULLET_MUG = os.path.join(pybullet_data.getDataPath(), "objects", "mug.obj")


@pytest.fixture(scope="module")
def pybullet_mug():
    return load_external(PYBULLET_MUG, yaw_rad=-np.pi / 2)  # its handle is at +y in the file


def test_pybullet_mug_imports_repaired_with_open_handle(pybullet_mug):
    o = pybullet_mug
    assert o.mesh.is_watertight and o.mesh.body_count == 1 and o.mesh.volume > 0
    assert o.repairs and any("union" in r for r in o.repairs)  # the file's handle is an open tube
    assert not any("voxel" in r for r in o.repairs)
    assert 0.09 < o.size["height_m"] < 0.11  # the file is already in metres
    lo, hi = o.mesh.bounds
    assert abs(lo[2]) < 1e-9 and abs(lo[0] + hi[1]) < 0.01 and hi[0] > 0.07  # body axis at origin, handle +x
    hole = np.array([[x, 0.0, z] for x in (0.052, 0.057, 0.062) for z in (0.045, 0.055)])
    cavity = np.array(
        [[0.0, 0.0, z] for z in (0.02, 0.05, 0.09)] + [[0.025, 0.0, 0.06], [-0.025, 0.01, 0.06]]
    )
    for pts in (hole, cavity):
        assert not o.mesh.contains(pts).any()
        assert not points_in_parts(o.collision_parts, pts).any()
    assert len(o.collision_parts) > 3


def test_scale_target_height_and_shapenet_layout(tmp_path):
    mug = generate_object("mug", 2).mesh.copy()
    mug.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))  # z-up -> y-up
    model = tmp_path / "03797390" / "abc123" / "models"
    model.mkdir(parents=True)
    mug.apply_scale(10.0)
    mug.export(model / "model_normalized.obj")
    o = load_external(tmp_path / "03797390" / "abc123", y_up=True, target_height_m=0.1)
    assert o.name == "abc123" and np.isclose(o.size["height_m"], 0.1)
    assert o.mesh.extents[2] > o.mesh.extents[1]  # upright again
    stl = tmp_path / "box.stl"
    trimesh.creation.box((20.0, 30.0, 40.0)).export(stl)
    b = load_external(stl, scale=0.001)
    assert np.allclose(b.mesh.extents, (0.02, 0.03, 0.04))
    assert [r.split("(")[0] for r in b.repairs] == ["merge_vertices"]  # STL is a triangle soup
    ply = tmp_path / "box.ply"
    trimesh.creation.box((0.02, 0.03, 0.04)).export(ply)
    assert np.allclose(load_external(ply).mesh.bounds[0], (-0.01, -0.015, 0.0))


def test_missing_file_names_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothere.obj"):
        load_external(tmp_path / "nothere.obj")


@pytest.mark.parametrize(
    "content,name",
    [
        ("this is not an obj file\n\x00\x01garbage 1 2 3\nf a b c\n", "garbage.obj"),
        ("# only a comment\nv 0 0 0\nv 1 0 0\n", "empty.obj"),
        ("v 0 0 0\nv 0.1 0 0\nv 0.1 0.1 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 4\n", "flat.obj"),
    ],
)
def test_bad_files_raise_value_error_naming_the_file(tmp_path, content, name):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(ValueError, match=name):
        load_external(path)


def test_unsupported_suffix(tmp_path):
    path = tmp_path / "mesh.xyz"
    path.write_text("1 2 3\n")
    with pytest.raises(ValueError, match="mesh.xyz"):
        load_external(path)


def test_write_object_failure_leaves_nothing_partial(tmp_path, monkeypatch):
    o = generate_object("mug", 0)
    calls = {"n": 0}
    real = objio.obj_text

    def flaky(mesh):
        calls["n"] += 1
        if calls["n"] == 5:
            raise OSError("disk full (simulated)")
        return real(mesh)

    monkeypatch.setattr(objio, "obj_text", flaky)
    with pytest.raises(OSError, match="simulated"):
        write_object(o, tmp_path / "mug")
    assert list(tmp_path.iterdir()) == []

    monkeypatch.setattr(objio, "obj_text", real)
    write_object(o, tmp_path / "mug")
    before = {p: p.read_bytes() for p in (tmp_path / "mug").rglob("*") if p.is_file()}
    calls["n"] = 0
    monkeypatch.setattr(objio, "obj_text", flaky)
    with pytest.raises(OSError):
        write_object(generate_object("mug", 1), tmp_path / "mug")
    assert [p.name for p in tmp_path.iterdir()] == ["mug"]  # old folder kept, no temp left
    assert {p: p.read_bytes() for p in (tmp_path / "mug").rglob("*") if p.is_file()} == before


def test_write_object_replaces_existing(tmp_path):
    write_object(generate_object("can", 0), tmp_path / "o")
    write_object(generate_object("bowl", 0), tmp_path / "o")
    assert read_object(tmp_path / "o").family == "bowl"
    assert [p.name for p in tmp_path.iterdir()] == ["o"]


def test_read_object_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="meta.json"):
        read_object(tmp_path / "none")
    write_object(generate_object("box", 0), tmp_path / "o")
    (tmp_path / "o" / "collision" / "part_000.obj").write_text("f 1 2 x\n")
    with pytest.raises(ValueError, match="part_000.obj"):
        read_object(tmp_path / "o")
    (tmp_path / "o" / "collision" / "part_000.obj").unlink()
    with pytest.raises(FileNotFoundError, match="part_000.obj"):
        read_object(tmp_path / "o")
    (tmp_path / "o" / "meta.json").write_text("{not json")
    with pytest.raises(ValueError, match="meta.json"):
        read_object(tmp_path / "o")


def _bowtie(path):
    """Two closed tetrahedra sharing one edge: every edge is paired, but the shared edge
    has four faces, so the mesh is not a manifold and no hole filling can fix it."""
    v = "v 0 0 0\nv 0 0 0.05\nv 0.05 0 0\nv 0 0.05 0\nv -0.05 0 0\nv 0 -0.05 0\n"
    f = "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 1 5 2\nf 1 2 6\nf 1 6 5\nf 2 5 6\n"
    path.write_text(v + f)


def test_non_manifold_mesh_needs_reported_remesh(tmp_path):
    path = tmp_path / "bowtie.obj"
    _bowtie(path)
    with pytest.raises(ValueError, match="bowtie.obj.*separate solids"):
        load_external(path, cfg=ImportConfig(repair=RepairConfig(allow_remesh=False)))
    o = load_external(
        path,
        cfg=ImportConfig(
            repair=RepairConfig(voxels_per_extent=48), collision=DecompositionConfig(vhacd_resolution=20_000)
        ),
    )
    assert any(r.startswith("voxel_remesh") for r in o.repairs)
    assert o.mesh.is_watertight and o.mesh.volume > 0


def test_meta_json_carries_the_import_report_without_times(pybullet_mug, tmp_path):
    write_object(pybullet_mug, tmp_path / "mug")
    meta = json.loads((tmp_path / "mug" / "meta.json").read_text())
    assert meta["import"]["repairs"] == pybullet_mug.repairs and "times_s" not in meta["import"]
    assert meta["import"]["collision"]["method"] == "vhacd"
    assert read_object(tmp_path / "mug").import_report == meta["import"]
    assert pybullet_mug.import_report["times_s"]["total"] > 0
