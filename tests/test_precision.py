"""Table 2 (stage `precision`): candidates around the expert grasp, normalisation, success
fields and the markdown beside the paper's numbers."""

import numpy as np
import pytest
import torch

from surfgrasp.geometry.se3 import se3_log
from surfgrasp.geometry.transforms import invert_T, yaw_T
from surfgrasp.pipeline.precision import METHODS, expert_candidates, markdown_table, summarise
from surfgrasp.report import paper
from surfgrasp.report.tables import table2
from surfgrasp.training.fitting import PerturbConfig
from surfgrasp.transfer.config import TransferConfig
from surfgrasp.transfer.surface_model import SurfaceModel

MPU = 0.07


def expert() -> np.ndarray:
    """A handle grasp 7 cm out along +x of a mug turned by 30 deg, 4.5 cm up."""
    T = yaw_T(np.radians(30.0)) @ np.array([[0.0, 0, -1, 0.07], [0, 1, 0, 0], [1, 0, 0, 0.045], [0, 0, 0, 1]])
    T[:3, 3] += [0.2, -0.1, 0.0]
    return T


def model(T_A_G: np.ndarray) -> SurfaceModel:
    return SurfaceModel("handle", None, "anchor", np.eye(4), T_A_G, 0.02, MPU, None, None)


def units_to_m(T: np.ndarray) -> np.ndarray:
    out = np.array(T)
    out[..., :3, 3] *= MPU
    return out


@pytest.mark.parametrize("T_A_G", [np.eye(4), yaw_T(0.3)])
def test_unperturbed_candidates_put_the_grasp_on_the_expert_pose(T_A_G):
    T_A_G = T_A_G.copy()
    T_A_G[:3, 3] = [0.01, 0.0, -0.02]
    pc = PerturbConfig(n_per_base=5, se3_std=0.0, scale_min=1.0, scale_max=1.0)
    T, scale0 = expert_candidates(model(T_A_G), expert(), pc, torch.Generator().manual_seed(0))
    assert T.shape == (5, 4, 4) and tuple(scale0.shape) == (5, 3)
    for T_k in T:  # unfitted grasp = candidate frame @ T_A_G
        np.testing.assert_allclose(units_to_m(T_k) @ T_A_G, expert(), atol=1e-6)


def test_perturbed_candidates_are_centred_on_the_expert_pose():
    pc = PerturbConfig(n_per_base=4000, se3_std=0.2, scale_min=0.5, scale_max=2.0)
    T, scale0 = expert_candidates(model(np.eye(4)), expert(), pc, torch.Generator().manual_seed(1))
    base = expert().copy()
    base[:3, 3] /= MPU
    xi = se3_log(torch.tensor(invert_T(base)[None] @ T)).numpy()  # twists in the expert frame [units, rad]
    np.testing.assert_allclose(xi.mean(0), 0.0, atol=0.02)  # 4000 draws: the mean's std is 0.003
    np.testing.assert_allclose(xi.std(0), 0.2, atol=0.02)
    assert 0.5 <= float(scale0.min()) and float(scale0.max()) <= 2.0
    assert float(scale0.mean()) == pytest.approx(1.25, abs=0.05)


def cells(methods, yaws):
    """errs: ours 1 cm / 2 deg at 0 growing with yaw; naive 5x ours. success: ours all, naive none at 40."""
    errs, success = {}, {}
    for k, m in enumerate(methods):
        f = 5.0 if m == "naive" else 1.0
        errs[m] = {
            y: [(f * (0.01 + 0.001 * y) * (1 + 0.1 * i), f * np.radians(2.0 + y / 10)) for i in range(4)]
            for y in yaws
        }
        success[m] = {y: [not (m == "naive" and y == 40.0)] * 3 + [True] for y in yaws}
    return errs, success


def test_normalisation_puts_the_worst_cell_at_one_and_adds_success_fields():
    methods, yaws = ["ours", "ours-ring", "naive"], [0.0, 10.0, 40.0]
    errs, success = cells(methods, yaws)
    s = summarise(errs, success, methods, yaws, TransferConfig(seed=0))
    means = {(m, y): s[m][f"{y:g}"]["normalized_err_mean"] for m in methods for y in yaws}
    assert max(means.values()) == pytest.approx(1.0)
    assert max(means, key=means.get) == ("naive", 40.0)
    # pos/P + rot/R is linear in the errors: naive is 5x ours in both, so its cells are 5x too.
    assert means[("naive", 0.0)] == pytest.approx(5 * means[("ours", 0.0)])
    c = s["naive"]["40"]
    assert c["success_rate"] == 0.25 and c["n"] == 4 and 0.0 < c["ci_low"] < 0.25 < c["ci_high"] < 1.0
    assert s["ours"]["0"]["success_rate"] == 1.0 and s["ours"]["0"]["ci_high"] == 1.0
    assert s["methods"] == methods
    assert s["ours"]["10"]["pos_err_median_cm"] == pytest.approx(2.3)  # median of 2.0, 2.2, 2.4, 2.6
    assert s["ours"]["10"]["pos_err_quartiles_cm"] == pytest.approx([2.15, 2.45])  # numpy's linear quartiles
    np.testing.assert_allclose(s["ours"]["10"]["rot_err_median_deg"], 3.0)


def test_tables_show_every_method_and_the_papers_full_table2():
    methods, yaws = ["ours", "ours-ring", "naive"], [float(y) for y in paper.TABLE2_YAWS]
    s = summarise(*cells(methods, yaws), methods, yaws, TransferConfig(seed=0))
    s["objects"] = 4
    md = markdown_table(s, yaws)
    report = table2(s)
    for text in (md, report):
        assert "ours-ring" in text and "0.53 ± 0.8 / 88" in text  # the paper's NDF at 30 deg
        assert "1.00 ± 0.1 / 0" in text  # the paper's naive at 40 deg
        assert "25 [" in text  # naive's lift success at 40 deg (3 of 4 failed)
    assert "paper ndf" in report and "4 test mugs" in report


def test_methods_are_registered_by_name():
    assert {"ours", "ours-ring", "naive"} <= set(METHODS)
    assert TransferConfig(seed=0).precision.methods == ["ours", "ours-ring", "naive"]


def test_table2_uses_the_val_choices_of_the_mug_handle_row(tmp_path):
    """precision_config applies stage tune's choices for mugs-handle (its surface's fit
    settings, threshold, opening rule) and nothing chosen for other surfaces."""
    from types import SimpleNamespace

    from surfgrasp import io
    from surfgrasp.artifacts import Workspace
    from surfgrasp.pipeline.precision import precision_config
    from surfgrasp.transfer.choices import FORMAT
    from surfgrasp.transfer.config import RowSpec

    ws = Workspace(tmp_path)
    io.write_json(
        ws.choices_file,
        {
            "format": FORMAT,
            "patterns": {"mugs-handle": "ring"},
            "surfaces": {"handle": {"sphere_radius": 0.25, "prune_keep": 4}, "rim": {"prune_keep": 6}},
            "max_fit_error": {"handle": 0.1, "rim": 0.03},
            "cloud_opening_surfaces": ["cylinder", "handle"],
        },
    )
    tc = TransferConfig(seed=0, rows={"mugs-handle": RowSpec(["mug"], "handle")})
    chosen = precision_config(SimpleNamespace(transfer=tc), ws)
    assert (chosen.fit.sphere_radius, chosen.fit.prune_keep) == (0.25, 4)
    assert chosen.max_fit_error == 0.1 and chosen.opening.surfaces == ["cylinder", "handle"]
    assert chosen.candidates.pattern == "ring"
    # no Table 3 row of the mugs' handles: transfer as configured, no choices read
    none = TransferConfig(seed=0, rows={"bowls-rim": RowSpec(["bowl"], "rim")})
    assert precision_config(SimpleNamespace(transfer=none), ws) == none


def test_candidate_timing_leaves_the_first_transfer_of_the_process_untimed(monkeypatch):
    """Known answer on a fake clock: the warm-up transfer 'takes' 100 s, every timed one 1 s,
    so each count's mean is 1 s and the warm-up is not in it."""
    from types import SimpleNamespace

    from surfgrasp.pipeline import precision

    clock = {"t": 0.0}
    calls = []

    def fake_transfer(sm, cloud, cfg, gen, offset_m):
        calls.append(cfg.candidates.count)
        clock["t"] += 100.0 if len(calls) == 1 else 1.0
        return None, None

    scan = SimpleNamespace(scan=SimpleNamespace(points=np.zeros((5, 3), np.float32)))
    monkeypatch.setattr(precision, "transfer_ours", fake_transfer)
    monkeypatch.setattr(precision, "load_scan", lambda path: scan)
    monkeypatch.setattr(precision.time, "perf_counter", lambda: clock["t"])
    ws = SimpleNamespace(scan_file=lambda name: name)
    cfg = TransferConfig()
    names = ["a", "b", "c"]
    out = precision.time_candidates(None, ws, names, cfg, 0.1)
    counts = [str(n) for n in cfg.precision.timing_counts]
    assert list(out) == counts and all(v == pytest.approx(1.0) for v in out.values())
    k = cfg.precision.timing_objects or len(names)
    assert len(calls) == 1 + len(counts) * min(k, len(names))
    assert precision.time_candidates(None, ws, [], cfg, 0.1) == {}
