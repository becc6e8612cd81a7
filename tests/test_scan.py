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


def test_parallel_scans_match_serial_ones(tmp_path):
    """scan_objects on 2 worker processes writes the same clouds, poses and yaws as in one
    process (each scan is seeded on its own), and scans only val and test objects."""
    from surfgrasp import io
    from surfgrasp.artifacts import Workspace
    from surfgrasp.objects.io import write_object
    from surfgrasp.objects.registry import generate_object
    from surfgrasp.perception.config import SceneConfig
    from surfgrasp.pipeline.scan import scan_objects
    from surfgrasp.sim.config import ScanConfig, SimConfig
    from surfgrasp.tracking.trace import Trace

    results = {}
    for processes in (1, 2):
        ws = Workspace(tmp_path / f"p{processes}")
        entries = []
        for family, split, seed in [("mug", "test", 0), ("box", "val", 1), ("can", "train", 2)]:
            obj = generate_object(family, seed, name=f"{family}_{split}_{seed}")
            write_object(obj, ws.object_dir(obj.name))
            entries.append({"name": obj.name, "family": family, "split": split, "seed": seed})
        io.write_json(ws.index_file, {"objects": entries})
        # small views sample a surface every ~8 mm: cluster wider, as the smoke experiment does
        cam = ScanConfig(
            num_views=2,
            width_px=64,
            height_px=48,
            segment=SceneConfig(cluster_eps_m=0.02, cluster_min_points=4, min_object_points=20),
        )
        trace = Trace(tmp_path / f"p{processes}.rrd", "scan_test", enabled=False)
        m = scan_objects(SimConfig(), cam, 0, ws, trace, yaws=2, progress=False, processes=processes)
        assert m["scans"] == 4 and m["objects"] == 2  # the train can is not scanned
        assert m["ideal_sensing_scans"] == 1  # the test mug's first yaw, for the sensing ablation
        results[processes] = {f.name: load_scan(f) for f in sorted(ws.scans_dir.glob("*.npz"))}
    assert list(results[1]) == list(results[2]) and len(results[1]) == 5
    ideal, sensed = results[1]["mug_test_0__yaw0__ideal.npz"], results[1]["mug_test_0__yaw0.npz"]
    # the same placement, sensed with the mask and exact depth: the same object, other points
    np.testing.assert_array_equal(ideal.scan.T_W_O, sensed.scan.T_W_O)
    assert ideal.yaw == sensed.yaw and not np.array_equal(ideal.scan.points, sensed.scan.points)
    for name, a in results[1].items():
        b = results[2][name]
        assert len(a.scan.points) > 50  # the segmented object, not an empty cloud
        np.testing.assert_array_equal(a.scan.points, b.scan.points)
        np.testing.assert_array_equal(a.scan.T_W_O, b.scan.T_W_O)
        assert a.yaw == b.yaw
