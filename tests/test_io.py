import numpy as np
import pytest

from surfgrasp import io


def test_atomic_path_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.json"
    with pytest.raises(RuntimeError), io.atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []


def test_atomic_dir_keeps_old_contents_on_failure(tmp_path):
    target = tmp_path / "meshes"
    target.mkdir()
    (target / "old.txt").write_text("old")
    with pytest.raises(RuntimeError), io.atomic_dir(target) as tmp:
        (tmp / "new.txt").write_text("new")
        raise RuntimeError("interrupted")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["meshes"]
    assert [p.name for p in target.iterdir()] == ["old.txt"]


def test_npz_is_byte_deterministic_and_round_trips(tmp_path):
    arrays = {"points": np.arange(12, dtype=np.float32).reshape(4, 3), "sdf": np.ones(4, np.float32)}
    io.save_npz(tmp_path / "a.npz", arrays)
    io.save_npz(tmp_path / "b.npz", arrays)
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    loaded = io.load_npz(tmp_path / "a.npz", required=("points", "sdf"))
    np.testing.assert_array_equal(loaded["points"], arrays["points"])


def test_npz_errors_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.npz"):
        io.load_npz(tmp_path / "missing.npz")
    bad = tmp_path / "bad.npz"
    bad.write_text("not a zip")
    with pytest.raises(ValueError, match="bad.npz"):
        io.load_npz(bad)
    io.save_npz(tmp_path / "part.npz", {"points": np.zeros((1, 3), np.float32)})
    with pytest.raises(ValueError, match=r"part.npz: missing arrays \['sdf'\]"):
        io.load_npz(tmp_path / "part.npz", required=("points", "sdf"))


def test_npz_refuses_pickled_objects(tmp_path):
    path = tmp_path / "obj.npz"
    np.savez(path, payload=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ValueError, match="obj.npz"):
        io.load_npz(path)


def test_read_json_errors_name_the_file(tmp_path):
    bad = tmp_path / "meta.json"
    bad.write_text("{broken")
    with pytest.raises(ValueError, match="meta.json: not valid JSON"):
        io.read_json(bad)
