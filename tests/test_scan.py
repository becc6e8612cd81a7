"""Stage `scan` library: per-object seeds and the scan file round trip.
(A known box scanned onto its faces: tests/sim/test_camera.py.)"""

import numpy as np

from surfgrasp.artifacts import Scan, ScanRecord, load_scan, object_seed, save_scan


def test_object_seed_is_stable_and_distinct():
    assert object_seed(0, "mug_test_000") == object_seed(0, "mug_test_000")
    assert object_seed(0, "mug_test_000") != object_seed(0, "mug_test_001")
    assert object_seed(0, "mug_test_000") != object_seed(1, "mug_test_000")


def test_scan_file_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    T = np.eye(4)
    T[:3, 3] = [0.1, 0.2, 0.0]
    scan = Scan(
        rng.normal(size=(50, 3)).astype(np.float32),
        np.repeat(np.eye(3)[None], 2, 0),
        np.repeat(np.eye(4)[None], 2, 0),
        (160, 120),
        T,
    )
    save_scan(tmp_path / "a.npz", ScanRecord(scan, 1.25))
    back = load_scan(tmp_path / "a.npz")
    np.testing.assert_array_equal(back.scan.points, scan.points)
    np.testing.assert_array_equal(back.scan.T_W_O, T)
    assert back.scan.image_size == (160, 120) and back.yaw == 1.25 and back.scan.K.shape == (2, 3, 3)
