"""The real development set's plumbing: package sources, meshes in several files, annotated
expert grasps, groups that keep objects to their own rows, and the set itself."""

from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from surfgrasp.artifacts import GraspSpec
from surfgrasp.config.compose import load_params
from surfgrasp.config.schema import ExternalSource, MeshPart
from surfgrasp.objects.annotations import check_annotations, parse_grasp, read_annotations
from surfgrasp.objects.external import load_external
from surfgrasp.objects.grasps import grasp_frame
from surfgrasp.objects.import_config import ImportConfig
from surfgrasp.objects.repair import ImportReport, drop_nonmanifold_faces
from surfgrasp.pipeline.prepare import load_externals, part_transform, resolve_source
from surfgrasp.pipeline.transfer import expert_result
from surfgrasp.transfer.config import RowSpec
from surfgrasp.transfer.rows import row_objects

ROOT = Path(__file__).resolve().parents[2]
MAX_OPENING = 0.08


def _box_file(path: Path, extents, centre=(0.0, 0.0, 0.0)) -> Path:
    box = trimesh.creation.box(extents=extents)
    box.apply_translation(centre)
    box.export(path)
    return path


# -- sources ---------------------------------------------------------------------------
def test_package_sources_resolve_inside_the_installed_package_without_importing_it(tmp_path, monkeypatch):
    pkg = tmp_path / "fakeassets"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "__init__.py").write_text("raise RuntimeError('imported')\n")
    _box_file(pkg / "meshes" / "b.stl", (0.05, 0.05, 0.1))
    monkeypatch.syspath_prepend(str(tmp_path))
    assert resolve_source("fakeassets:meshes/b.stl", ROOT) == pkg / "meshes" / "b.stl"
    with pytest.raises(FileNotFoundError, match="'fakeassets:meshes/none.stl'.*does not exist"):
        resolve_source("fakeassets:meshes/none.stl", ROOT)
    with pytest.raises(
        FileNotFoundError, match="package 'no_such_pkg_xyz' is not installed.*requirements-assets"
    ):
        resolve_source("no_such_pkg_xyz:a.stl", ROOT)
    # a path relative to the project (and an absolute one) is not a package source
    rel = _box_file(tmp_path / "rel.stl", (0.05, 0.05, 0.1))
    assert resolve_source(str(rel), ROOT) == rel
    assert resolve_source("data/real/README.md", ROOT) == ROOT / "data/real/README.md"


def test_parts_are_placed_in_the_source_frame_and_joined(tmp_path):
    body = _box_file(tmp_path / "body.stl", (0.06, 0.06, 0.08), centre=(0, 0, 0.04))
    bar = _box_file(tmp_path / "bar.stl", (0.01, 0.02, 0.04))
    part = MeshPart(path=str(bar), xyz=[0.035, 0.0, 0.04], rpy_deg=[0.0, 0.0, 90.0])
    T = part_transform(part)
    np.testing.assert_allclose(T[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-12)  # 90 deg about z
    o = load_external(body, parts=[(bar, T)])
    # the bar (turned: 2 cm along x) overlaps the body by 0.5 cm and reaches to x = 0.045
    np.testing.assert_allclose(o.mesh.bounds[1], [0.045, 0.03, 0.08], atol=1e-6)
    assert o.mesh.is_watertight and any(r.startswith("manifold_union") for r in o.repairs)
    with pytest.raises(ValueError, match="bar.*xyz must be 3 finite numbers"):
        part_transform(MeshPart(path="bar", xyz=[0.0, 1.0]))


# -- annotations -----------------------------------------------------------------------
def test_a_grasp_given_as_a_frame_or_a_matrix_is_the_same_grasp():
    frame = {"origin_m": [0.07, 0.0, 0.05], "approach": [-1, 0, 0], "closing": [0, 1, 0], "opening_m": 0.025}
    g = parse_grasp(frame, "f: handle", MAX_OPENING)
    np.testing.assert_allclose(g.T_obj_grasp, grasp_frame([0.07, 0, 0.05], [-1, 0, 0], [0, 1, 0]))
    np.testing.assert_allclose(g.T_obj_grasp[:3, 0], [0, 0, 1], atol=1e-12)  # x = y cross z
    m = parse_grasp({"T_obj_grasp": g.T_obj_grasp.tolist(), "opening_m": 0.025}, "f: handle", MAX_OPENING)
    np.testing.assert_allclose(m.T_obj_grasp, g.T_obj_grasp)
    assert m.opening_m == g.opening_m == 0.025


@pytest.mark.parametrize(
    "entry,message",
    [
        (
            {"origin_m": [0, 0], "approach": [1, 0, 0], "closing": [0, 1, 0], "opening_m": 0.02},
            "origin_m must be",
        ),
        (
            {"origin_m": [0, 0, 0], "approach": [1, 0, 0], "closing": [1, 1, 0], "opening_m": 0.02},
            "perpendicular",
        ),
        (
            {"origin_m": [0, 0, 0], "approach": [1, 0, 0], "closing": [0, 1, 0], "opening_m": 0.09},
            r"\(0, 0.08\]",
        ),
        ({"origin_m": [0, 0, 0], "approach": [1, 0, 0], "closing": [0, 1, 0]}, "keys"),
        ({"T_obj_grasp": (2 * np.eye(4)).tolist(), "opening_m": 0.02}, "rigid transform"),
        ({"T_obj_grasp": [[1, 0], [0, 1]], "opening_m": 0.02}, "4 x 4"),
        ([1, 2, 3], "expected a mapping"),
    ],
)
def test_malformed_grasps_are_named(entry, message):
    with pytest.raises(ValueError, match="f.yaml: rim.*" + message):
        parse_grasp(entry, "f.yaml: rim", MAX_OPENING)


def test_annotation_files_name_the_file_and_the_surface(tmp_path):
    path = tmp_path / "a.yaml"
    path.write_text(
        "bottom: {origin_m: [0, 0, 0], approach: [1, 0, 0], closing: [0, 1, 0], opening_m: 0.02}\n"
    )
    with pytest.raises(ValueError, match=r"a.yaml: unknown surface\(s\) \['bottom'\]; allowed"):
        read_annotations(path, MAX_OPENING)
    path.write_text("handle: [unclosed\n")
    with pytest.raises(ValueError, match="a.yaml: not valid YAML"):
        read_annotations(path, MAX_OPENING)
    with pytest.raises(FileNotFoundError, match="none.yaml: grasp annotation file not found"):
        read_annotations(tmp_path / "none.yaml", MAX_OPENING)


def test_a_grasp_that_does_not_close_across_material_fails_the_import(tmp_path):
    box = trimesh.creation.box(extents=(0.04, 0.04, 0.1))
    box.apply_translation((0, 0, 0.05))
    across = GraspSpec(grasp_frame([0, 0, 0.05], [1, 0, 0], [0, 1, 0]), 0.054)  # pads 7 mm outside
    check_annotations(box, {"cylinder": across}, tmp_path / "a.yaml")
    inside = GraspSpec(across.T_obj_grasp, 0.03)  # the pads start inside the box
    beside = GraspSpec(grasp_frame([0.1, 0, 0.05], [1, 0, 0], [0, 1, 0]), 0.054)  # closes on air
    for bad in (inside, beside):
        with pytest.raises(ValueError, match="a.yaml: cylinder grasp does not close across material"):
            check_annotations(box, {"cylinder": bad}, tmp_path / "a.yaml")


def test_external_sources_carry_their_group_and_annotated_grasps(tmp_path):
    _box_file(tmp_path / "carton.stl", (0.044, 0.044, 0.16))
    (tmp_path / "carton.yaml").write_text(
        yaml.safe_dump(
            {
                "cylinder": {
                    "origin_m": [0, 0, 0.064],
                    "approach": [1, 0, 0],
                    "closing": [0, 1, 0],
                    "opening_m": 0.058,
                }
            }
        )
    )
    src = ExternalSource(path="carton.stl", family="box", group="real", name="carton", grasps="carton.yaml")
    ((entry, obj),) = load_externals([src], tmp_path, ImportConfig())
    assert (entry.name, entry.family, entry.group, entry.split) == ("carton", "box", "real", "test")
    np.testing.assert_allclose(obj.grasps["cylinder"].T_obj_grasp[:3, 3], [0, 0, 0.064])
    (tmp_path / "many").mkdir()
    for n in ("a", "b"):
        _box_file(tmp_path / "many" / f"{n}.stl", (0.04, 0.04, 0.1))
    many = ExternalSource(path="many", family="box", grasps="carton.yaml")
    with pytest.raises(ValueError, match="'many': parts and grasps belong to one object.*2 meshes"):
        load_externals([many], tmp_path, ImportConfig())


# -- repair of the defects the real meshes have ------------------------------------------
def _open_can(with_fin: bool) -> trimesh.Trimesh:
    """A 64-sided can 5 cm across and 8 cm tall without its lid and, ``with_fin``, a fin of
    2 triangles on one bottom edge: that edge has 4 faces (not a manifold), as robosuite's
    can has one."""
    can = trimesh.creation.cylinder(radius=0.025, height=0.08, sections=64)
    can.apply_translation((0, 0, 0.04))
    keep = ~np.isclose(can.triangles_center[:, 2], 0.08)
    v, f = can.vertices.copy(), can.faces[keep]
    if with_fin:
        a, b = can.faces[np.argmax(np.isclose(can.triangles_center[:, 2], 0.0))][:2]
        v = np.vstack([v, [0.0, -0.05, -0.01], [0.0, -0.05, -0.02]])
        f = np.vstack([f, [[a, b, len(v) - 2], [b, a, len(v) - 1]]])
    return trimesh.Trimesh(v, f, process=False)


def test_faces_on_a_non_manifold_edge_are_dropped_and_the_holes_capped():
    from surfgrasp.objects import repair

    mesh = _open_can(with_fin=True)
    dropped, n = drop_nonmanifold_faces(mesh)
    assert n == 4 and len(dropped.faces) == len(mesh.faces) - 4
    assert drop_nonmanifold_faces(mesh, max_fraction=0.01) == (mesh, 0)  # too many to drop
    # the body as the import's split hands it over: the fin's faces with the can's
    report = ImportReport()
    solid = repair.close_body(mesh, 0, ImportConfig().repair, report)
    assert solid.is_watertight and solid.is_winding_consistent
    closed = trimesh.creation.cylinder(radius=0.025, height=0.08, sections=64)
    assert solid.volume == pytest.approx(closed.volume, rel=0.05)  # the can, closed; the fin gone
    assert report.repairs[0] == "drop_nonmanifold_faces(body 0: 4)"
    assert report.repairs[1].startswith("cap_boundary_loops(body 0:")
    assert not any(r.startswith(("meshfix", "voxel")) for r in report.repairs)


def test_a_meshfix_result_that_lost_most_of_the_body_is_rejected(monkeypatch):
    from surfgrasp.objects import repair

    tiny = trimesh.creation.box(extents=(0.004, 0.004, 0.008))
    monkeypatch.setattr(repair, "meshfix", lambda body: tiny)  # MeshFix "closing" by keeping a sliver
    monkeypatch.setattr(repair, "_is_manifold", lambda m: False)  # so the caps are not tried first
    report = ImportReport()
    out = repair.close_body(_open_can(with_fin=False), 0, ImportConfig().repair, report)
    assert "meshfix_rejected(body 0: kept 1% of the area)" in report.repairs
    assert any(r.startswith("voxel_remesh(body 0") for r in report.repairs)
    assert out.area > 0.5 * _open_can(with_fin=False).area


# -- groups and the expert method --------------------------------------------------------
def test_rows_take_only_the_objects_of_their_group():
    index = [
        {"name": "mug_test_000", "family": "mug", "split": "test", "group": ""},
        {"name": "old_entry", "family": "mug", "split": "test"},  # an index written before groups
        {"name": "real_mug", "family": "mug", "split": "test", "group": "real"},
    ]
    mugs = row_objects(index, RowSpec(families=["mug"], surface="handle"))
    real = row_objects(index, RowSpec(families=["mug"], surface="handle", group="real"))
    assert [e["name"] for e in mugs] == ["mug_test_000", "old_entry"]
    assert [e["name"] for e in real] == ["real_mug"]


def test_expert_is_the_annotated_grasp_at_the_scanned_pose():
    T_O_G = grasp_frame([0.07, 0, 0.05], [-1, 0, 0], [0, 1, 0])
    T_W_O = np.eye(4)
    T_W_O[:3, :3] = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 0, 1])[:3, :3]
    T_W_O[:3, 3] = [0.5, 0.1, 0.0]
    r = expert_result(GraspSpec(T_O_G, 0.025), "handle", T_W_O, 0.1)
    np.testing.assert_allclose(r.T_world_grasp[:3, 3], [0.5, 0.17, 0.05], atol=1e-12)
    # the pre-grasp is 10 cm back along the approach (world -y here: the grasp approaches +... -x of O)
    np.testing.assert_allclose(r.T_world_pregrasp[:3, 3], [0.5, 0.27, 0.05], atol=1e-12)
    assert (r.method, r.opening_m, r.accepted) == ("expert", 0.025, True)


def test_the_default_real_set_is_its_own_rows_with_an_annotation_per_surface():
    cfg = load_params(ROOT / "params.yaml")
    sources = [s for s in cfg.data.prepare.external if s.group == "real"]
    assert len(sources) == 25 and len({s.name for s in sources}) == 25
    rows = {r: s for r, s in cfg.transfer.rows.items() if s.group == "real"}
    assert set(rows) == {"real-handle", "real-rim", "real-cylinder"}
    assert all(s.expert for s in rows.values())
    # a val part and a test part in every row; the first seven (the set before YCB's) are test
    assert {s.split for s in sources} == {"val", "test"}
    assert all(s.split == "test" for s in sources[:7])
    for row, spec in rows.items():
        splits = {s.split for s in sources if s.family in spec.families}
        assert splits == {"val", "test"}, row
    for src in sources:
        grasps = read_annotations(ROOT / src.grasps, MAX_OPENING)
        # every row that takes the object's family has the object's annotation of its surface
        for row, spec in rows.items():
            if src.family in spec.families:
                assert spec.surface in grasps, (src.name, row)
    # no other row takes a real object
    assert all(not s.group for r, s in cfg.transfer.rows.items() if r not in rows)
