"""surfgrasp.artifacts: one root search, and stage records written and read back."""

from __future__ import annotations

import json

import numpy as np
import pytest

from surfgrasp import artifacts as art


def _project(tmp_path):
    for marker in ("dvc.yaml", "pyproject.toml"):
        (tmp_path / marker).write_text("")
    (tmp_path / "sub").mkdir()
    return tmp_path.resolve()


def test_roots_search_upward_and_only_find_root_follows_dvc_root(tmp_path, monkeypatch):
    (tmp_path / "copy").mkdir()
    root = _project(tmp_path / "copy")
    monkeypatch.chdir(root / "sub")
    monkeypatch.delenv("DVC_ROOT", raising=False)
    assert art.find_root() == root and art.Workspace.here().root == root
    # A queued DVC experiment runs in a temporary copy with DVC_ROOT naming the parent
    # repository: the MLflow store is the parent's, the outputs are the copy's.
    monkeypatch.setenv("DVC_ROOT", str(tmp_path / "parent"))
    assert art.find_root() == (tmp_path / "parent").resolve()
    assert art.Workspace.here().root == root
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FileNotFoundError, match="no surfgrasp project"):
        art.Workspace.here()


def test_object_files_and_records_round_trip(tmp_path):
    ws = art.Workspace(tmp_path)
    assert ws.mesh_file("mug_000") == tmp_path / "data/meshes/mug_000/mesh.obj"
    part = art.collision_part_file(ws.object_dir("a"), 3)
    assert part == tmp_path / "data/meshes/a/collision/part_003.obj"
    entries = [
        {"name": "a", "family": "mug", "split": "test", "seed": 1, "source": "procedural", "grasps": []}
    ]
    art.write_index(ws.meshes_dir, entries)
    assert art.read_index(ws) == entries
    grasp = art.GraspSpec(np.eye(4), 0.031)
    ws.object_dir("a").mkdir(parents=True, exist_ok=True)
    ws.meta_file("a").write_text(f'{{"grasps": {{"handle": {json.dumps(grasp.to_json())}}}}}')
    back = art.read_grasp(ws, "a", "handle")
    assert np.array_equal(back.T_obj_grasp, np.eye(4)) and back.opening_m == 0.031
    with pytest.raises(ValueError, match="no 'rim' grasp"):
        art.read_grasp(ws, "a", "rim")
    art.write_grasps(ws, [{"row": "r", "object": "a"}])
    assert art.read_grasps(ws) == [{"row": "r", "object": "a"}]
    assert json.loads(ws.grasps_file.read_text())["format"] == art.GRASPS_FORMAT


def test_sdf_samples_round_trip(tmp_path):
    ws = art.Workspace(tmp_path)
    rng = np.random.default_rng(0)
    s = art.SdfSamples(
        rng.normal(size=(5, 3)).astype(np.float32),
        rng.normal(size=5).astype(np.float32),
        np.zeros((2, 3), np.float32),
        np.ones((2, 3), np.float32),
        np.zeros(3, np.float32),
        np.float32(0.1),
    )
    art.save_samples(ws.sdf_file("a"), s)
    back = art.load_samples(ws, "a")
    # (a scalar comes back as a 1-element array: io.save_npz stores at least 1-d arrays)
    for k in art.SDF_KEYS:
        assert np.array_equal(np.reshape(getattr(back, k), -1), np.reshape(getattr(s, k), -1)), k
