"""Procedural families: valid solids, sizes, determinism, grasps and collision parts."""

import numpy as np
import pytest
import trimesh

from surfgrasp.artifacts import GraspSpec
from surfgrasp.objects.collision import points_in_parts
from surfgrasp.objects.grasps import closes_across_material, finger_points
from surfgrasp.objects.io import read_object, write_object
from surfgrasp.objects.meshing import mesh_problems
from surfgrasp.objects.params import FamilyParams
from surfgrasp.objects.registry import FAMILIES, generate_object

SEEDS = (0, 1, 7)
# realistic extents (x, y, z) per family in metres: (low, high) per axis
EXTENTS = {
    "mug": ((0.09, 0.16), (0.06, 0.10), (0.08, 0.12)),
    "bowl": ((0.12, 0.20), (0.12, 0.20), (0.05, 0.09)),
    "bottle": ((0.04, 0.10), (0.04, 0.065), (0.16, 0.30)),
    "can": ((0.05, 0.067), (0.05, 0.067), (0.09, 0.16)),
    "box": ((0.06, 0.20), (0.03, 0.065), (0.08, 0.25)),
    "bag": ((0.16, 0.36), (0.08, 0.15), (0.25, 0.43)),
    "headphones": ((0.18, 0.28), (0.1, 0.18), (0.03, 0.045)),
    "prim_cylinder": ((0.02, 0.067), (0.02, 0.067), (0.08, 0.25)),
    "prim_cuboid": ((0.02, 0.067), (0.02, 0.067), (0.08, 0.25)),
    "cup": ((0.07, 0.13), (0.045, 0.085), (0.055, 0.08)),
    "pitcher": ((0.14, 0.25), (0.09, 0.16), (0.16, 0.24)),
}
# families made by the mug generator (objects/mug.py) at their own size ranges
MUG_LIKE = ("mug", "cup", "pitcher")
# the Panda finger's tip lies this far past G along the approach (finger.obj's top at z 0.0538
# of the finger link, whose joint sits at 0.0584 of panda_hand; G at 0.1034: sim/gripper.py)
FINGERTIP_PAST_G_M = 0.0089
CASES = [(f, s) for f in FAMILIES for s in SEEDS]
_CACHE = {}


def obj(family, seed):
    if (family, seed) not in _CACHE:
        _CACHE[family, seed] = generate_object(family, seed)
    return _CACHE[family, seed]


def test_families_listed_and_unknown_rejected():
    assert set(EXTENTS) == set(FAMILIES)
    with pytest.raises(ValueError, match="mug.*bowl"):
        generate_object("teapot", 0)


@pytest.mark.parametrize("family,seed", CASES)
def test_mesh_is_clean_solid(family, seed):
    o = obj(family, seed)
    assert mesh_problems(o.mesh) == []
    assert o.mesh.is_watertight and o.mesh.volume > 0 and o.mesh.body_count == 1
    assert len(o.mesh.faces) <= 20_000
    if family in MUG_LIKE:
        assert len(o.mesh.faces) >= 5_000


@pytest.mark.parametrize("family,seed", CASES)
def test_canonical_frame_and_sizes(family, seed):
    o = obj(family, seed)
    lo, hi = o.mesh.bounds
    assert abs(lo[2]) < 1e-9
    for axis, (low, high) in enumerate(EXTENTS[family]):
        assert low <= hi[axis] - lo[axis] <= high, (axis, hi - lo)
    if family in MUG_LIKE:  # handle toward +x
        assert hi[0] > -lo[0] + 0.02


@pytest.mark.parametrize("family", FAMILIES)
def test_same_seed_byte_identical_and_seeds_differ(family, tmp_path):
    a, b = generate_object(family, 3), generate_object(family, 3)
    write_object(a, tmp_path / "a")
    write_object(b, tmp_path / "b")
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(tmp_path / "b") for p in (tmp_path / "b").rglob("*") if p.is_file())
    for f in files:
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f
    c = generate_object(family, 4)
    assert not np.allclose(a.mesh.bounds, c.mesh.bounds)


@pytest.mark.parametrize("family,seed", CASES)
def test_grasps_are_frames_that_close_across_material(family, seed):
    o = obj(family, seed)
    expected = {
        **{f: {"handle", "rim"} for f in MUG_LIKE},
        "bowl": {"rim"},
        "bag": {"handle"},
        "headphones": {"rim"},
    }
    assert set(o.grasps) == expected.get(family, {"cylinder"})
    for g in o.grasps.values():
        R = g.T_obj_grasp[:3, :3]
        assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
        assert 0 < g.opening_m <= 0.08
        assert closes_across_material(o.mesh, g)


@pytest.mark.parametrize("seed", SEEDS)
def test_mug_handle_grasp_and_hole(seed):
    o = obj("mug", seed)
    s, g = o.size, o.grasps["handle"]
    origin = g.T_obj_grasp[:3, 3]
    # Radial approach (-x) onto the outer bar, closing across its width (y).
    assert np.allclose(g.T_obj_grasp[:3, 2], [-1, 0, 0]) and np.allclose(g.T_obj_grasp[:3, 1], [0, 1, 0])
    assert np.isclose(g.opening_m, s["handle_width_m"] + 2 * FamilyParams().grasp.handle_clearance_m)
    assert o.mesh.contains(origin[None])[0]  # in the bar's material ...
    inner_x = origin[0] - 0.5 * s["handle_thickness_m"] - s["handle_gap_m"]
    assert np.hypot(origin[0], origin[1]) > inner_x + s["handle_gap_m"] - 1e-9  # ... not in the body
    assert s["handle_gap_m"] >= 0.022  # Panda finger 1 cm thick + 1.2 cm clearance
    assert s["handle_span_m"] - s["handle_thickness_m"] >= 0.025  # finger 2 cm wide
    hole = np.array(
        [
            [inner_x + f * s["handle_gap_m"], y, s["handle_center_z_m"]]
            for f in (0.2, 0.5, 0.8)
            for y in (-0.004, 0.0, 0.004)
        ]
    )
    assert not o.mesh.contains(hole).any()
    assert not points_in_parts(o.collision_parts, hole).any()
    a, b = finger_points(g)
    assert not o.mesh.contains(np.stack([a, b])).any()


@pytest.mark.parametrize("family,seed", [(f, s) for f in MUG_LIKE for s in SEEDS])
def test_handle_grasp_of_every_mug_size_keeps_the_fingertips_in_an_open_hole(family, seed):
    """Cups (small holes) and pitchers (large handles) get the mug's radial handle grasp: the
    pads straddle the bar, and the fingertips, 8.9 mm past G, stop short of the body wall."""
    o = obj(family, seed)
    s, g = o.size, o.grasps["handle"]
    origin = g.T_obj_grasp[:3, 3]
    assert np.allclose(g.T_obj_grasp[:3, 2], [-1, 0, 0]) and np.allclose(g.T_obj_grasp[:3, 1], [0, 1, 0])
    assert np.isclose(g.opening_m, s["handle_width_m"] + 2 * FamilyParams().grasp.handle_clearance_m)
    assert g.opening_m <= FamilyParams().grasp.max_opening_m
    assert o.mesh.contains(origin[None])[0]  # in the bar's material
    inner_x = origin[0] - 0.5 * s["handle_thickness_m"] - s["handle_gap_m"]  # the wall at the hole
    assert np.isclose(inner_x, s["radius_m"], atol=0.006)  # barrel / taper move it a few mm
    assert origin[0] - FINGERTIP_PAST_G_M > inner_x + 0.005  # 5 mm of free hole before the wall
    hole = np.array(
        [
            [inner_x + f * s["handle_gap_m"], y, s["handle_center_z_m"]]
            for f in (0.2, 0.5, 0.8)
            for y in (-0.003, 0.0, 0.003)
        ]
    )
    assert not o.mesh.contains(hole).any()
    assert not points_in_parts(o.collision_parts, hole).any()
    a, b = finger_points(g)
    assert not o.mesh.contains(np.stack([a, b])).any()


@pytest.mark.parametrize("family", ("cup", "pitcher"))
def test_cups_and_pitchers_are_valid_solids_with_a_handle_grasp_for_more_seeds(family):
    for seed in range(2, 7):
        o = generate_object(family, seed)
        assert mesh_problems(o.mesh) == [] and o.mesh.is_watertight and o.mesh.body_count == 1
        assert set(o.grasps) == {"handle", "rim"}
        assert all(closes_across_material(o.mesh, g) for g in o.grasps.values())


def test_cup_and_pitcher_sizes_lie_below_and_above_the_mugs():
    """Known answer from the configured ranges: cups are no taller than the shortest mug and
    their handles shorter than the shortest mug handle; pitchers are taller and wider than the
    largest mug, their handles longer; handle spans about half and twice a mug's."""
    p = FamilyParams()
    mug, cup, pitcher = p.mug, p.cup, p.pitcher
    assert cup.height_m[1] <= mug.height_m[0] and cup.radius_m[0] < mug.radius_m[0]
    assert cup.handle_span_m[1] < mug.handle_span_m[0] and cup.handle_gap_m[1] < mug.handle_gap_m[0]
    assert cup.wall_thickness_m[1] < mug.wall_thickness_m[1]  # thinner walls
    assert pitcher.height_m[0] > mug.height_m[1] and pitcher.radius_m[0] > mug.radius_m[1]
    assert pitcher.handle_span_m[0] > mug.handle_span_m[1]
    mid = {f: sum(getattr(p, f).handle_span_m) / 2 for f in MUG_LIKE}
    assert 0.4 < mid["cup"] / mid["mug"] < 0.7 and 1.7 < mid["pitcher"] / mid["mug"] < 2.5
    for seed in SEEDS:
        c, m, j = obj("cup", seed).size, obj("mug", seed).size, obj("pitcher", seed).size
        assert c["extent_z_m"] <= mug.height_m[0] + 1e-9 < m["extent_z_m"] <= mug.height_m[1] + 1e-9
        assert j["extent_z_m"] > mug.height_m[1] and j["radius_m"] > mug.radius_m[1]
        assert c["handle_span_m"] < mug.handle_span_m[0] < pitcher.handle_span_m[0] <= j["handle_span_m"]
        for size, rng in ((c, cup), (j, pitcher)):
            for key in ("height_m", "radius_m", "handle_gap_m", "handle_thickness_m", "handle_width_m"):
                low, high = getattr(rng, key)
                assert low <= size[key] <= high, (key, size[key])


@pytest.mark.parametrize("seed", SEEDS)
def test_bag_handle_hole_is_free(seed):
    o = obj("bag", seed)
    s, g = o.size, o.grasps["handle"]
    # From above (-z) onto the strap's apex, closing across the strap's width (y).
    assert np.allclose(g.T_obj_grasp[:3, 2], [0, 0, -1]) and np.allclose(g.T_obj_grasp[:3, 1], [0, 1, 0])
    assert np.isclose(g.T_obj_grasp[2, 3], s["height_m"] + s["handle_rise_m"])
    assert s["hole_height_m"] >= 0.04
    hole = np.array(
        [[x, 0.0, s["height_m"] + f * s["hole_height_m"]] for x in (-0.01, 0.0, 0.01) for f in (0.3, 0.6)]
    )
    assert not o.mesh.contains(hole).any()
    assert not points_in_parts(o.collision_parts, hole).any()


def cavity_points(o):
    s = o.size
    if o.family == "headphones":
        r, z0, z1, c = (
            s["cup_radius_m"] - s["cup_wall_m"],
            s["cup_bottom_m"],
            s["cup_height_m"],
            (0.5 * s["cup_distance_m"], 0.0),
        )
    elif o.family == "bowl":
        r, z0, z1, c = 0.5 * s["foot_radius_m"], s["bottom_thickness_m"], s["height_m"], (0.0, 0.0)
    else:
        r, z0, z1, c = s["radius_m"] - 0.01, s["bottom_thickness_m"], s["height_m"], (0.0, 0.0)
    zs = np.linspace(z0 + 0.003, z1 - 0.003, 5)
    return np.array(
        [
            [c[0] + f * r * np.cos(a), c[1] + f * r * np.sin(a), z]
            for z in zs
            for f in (0.0, 0.8)
            for a in np.linspace(0, 2 * np.pi, 6, endpoint=False)
        ]
    )


@pytest.mark.parametrize("family,seed", [(f, s) for f in (*MUG_LIKE, "bowl", "headphones") for s in SEEDS])
def test_cavity_free_and_rim_grasp_in_wall(family, seed):
    o = obj(family, seed)
    pts = cavity_points(o)
    assert not o.mesh.contains(pts).any()
    assert not points_in_parts(o.collision_parts, pts).any()
    g = o.grasps["rim"]
    # From above, down along the wall: tilted from -z by the wall slope (barrel / tapered
    # mugs, < 20 deg) and always in the xz plane, closing radially.
    a = g.T_obj_grasp[:3, 2]
    assert a[2] < -np.cos(np.radians(20)) and abs(a[1]) < 1e-12 and abs(g.T_obj_grasp[1, 1]) < 1e-12
    origin = g.T_obj_grasp[:3, 3]
    assert o.mesh.contains(origin[None])[0]
    wall = o.size.get("wall_thickness_m", o.size.get("cup_wall_m"))
    assert np.isclose(g.opening_m, wall + 2 * FamilyParams().grasp.rim_clearance_m)
    if family in MUG_LIKE:
        assert origin[0] < 0  # opposite the handle


@pytest.mark.parametrize(
    "family,seed", [(f, s) for f in ("bottle", "can", "box", "prim_cylinder", "prim_cuboid") for s in SEEDS]
)
def test_cylinder_grasp(family, seed):
    o = obj(family, seed)
    g = o.grasps["cylinder"]
    assert np.allclose(g.T_obj_grasp[:3, 2], [1, 0, 0]) and np.allclose(g.T_obj_grasp[:3, 1], [0, 1, 0])
    assert o.size["width_y_m"] < g.opening_m <= 0.08
    assert 0 < g.T_obj_grasp[2, 3] < o.size.get("shoulder_z_m", o.size["height_m"])


@pytest.mark.parametrize("family,seed", CASES)
def test_collision_parts_are_convex_and_cover_the_mesh(family, seed):
    o = obj(family, seed)
    assert all(p.is_watertight and p.is_convex for p in o.collision_parts)
    assert family in ("can", "box", "prim_cylinder", "prim_cuboid", "bottle") or len(o.collision_parts) > 1
    surface, faces = trimesh.sample.sample_surface(o.mesh, 1500, seed=0)
    inside = surface - 0.0015 * o.mesh.face_normals[faces]  # 1.5 mm under the skin: material
    assert points_in_parts(o.collision_parts, inside, tol=1e-4).mean() > 0.95


@pytest.mark.parametrize("family", FAMILIES)
def test_write_read_round_trip(family, tmp_path):
    o = obj(family, 0)
    write_object(o, tmp_path / "o")
    r = read_object(tmp_path / "o")
    assert (r.name, r.family, r.seed, r.repairs) == (o.name, o.family, o.seed, o.repairs)
    assert np.allclose(r.mesh.vertices, o.mesh.vertices, atol=1e-8) and np.array_equal(
        r.mesh.faces, o.mesh.faces
    )
    assert len(r.collision_parts) == len(o.collision_parts)
    for k, g in o.grasps.items():
        assert np.allclose(r.grasps[k].T_obj_grasp, g.T_obj_grasp, atol=1e-9)
        assert np.isclose(r.grasps[k].opening_m, g.opening_m)
    assert r.mesh.is_watertight


def test_grasp_spec_json_round_trip():
    T = np.eye(4)
    T[:3, 3] = (0.1, -0.2, 0.3)
    g = GraspSpec.from_json(GraspSpec(T, 0.04).to_json())
    assert np.array_equal(g.T_obj_grasp, T) and g.opening_m == 0.04
    with pytest.raises(ValueError):
        GraspSpec.from_json({"T_obj_grasp": [[1, 0], [0, 1]], "opening_m": 0.1})


@pytest.mark.slow
@pytest.mark.parametrize("family", FAMILIES)
def test_many_seeds_valid(family):
    for seed in range(40):
        o = generate_object(family, seed)
        assert mesh_problems(o.mesh) == []
        assert all(closes_across_material(o.mesh, g) for g in o.grasps.values())


def test_handle_paths_meet_the_bar_at_mid_height_and_the_ear_leans_out_above_it():
    """Known answers of the centreline: every shape runs from the top attach to the bottom one
    through (x0 + a, zc), where the grasp pinches the bar; the round and straight shapes are
    mirror-symmetric about zc, the ear reaches farther above it than below it."""
    from surfgrasp.objects.mug import EAR_LEAN, HANDLE_SHAPES, handle_path

    x0, a, zc, hb = 0.04, 0.03, 0.05, 0.028
    for shape in HANDLE_SHAPES:
        P = handle_path(shape, x0, a, zc, hb)
        assert np.allclose(P[0], [x0, zc + hb]) and np.allclose(P[-1], [x0, zc - hb])
        at_mid = np.interp(zc, P[::-1, 1], P[::-1, 0]) if shape in ("round", "ear") else P[:, 0].max()
        assert at_mid == pytest.approx(x0 + a, abs=1e-4)
        above, below = P[P[:, 1] > zc, 0].max(), P[P[:, 1] < zc, 0].max()
        if shape == "ear":
            assert above > x0 + a * (1 + 0.4 * EAR_LEAN**2) > x0 + a > below  # max ~ 1 + e^2 / 2
        else:
            assert above == pytest.approx(below, abs=1e-6)
    with pytest.raises(ValueError, match="handle shape 'loop'; allowed: round, d, square, ear"):
        handle_path("loop", x0, a, zc, hb)


@pytest.mark.parametrize("family", MUG_LIKE)
def test_ear_handles_are_valid_solids_with_an_open_hole_and_the_radial_grasp(family):
    import dataclasses

    p = FamilyParams()
    p = dataclasses.replace(p, **{family: dataclasses.replace(getattr(p, family), handle_shapes=["ear"])})
    for seed in SEEDS:
        o = generate_object(family, seed, p)
        assert mesh_problems(o.mesh) == [] and o.mesh.body_count == 1
        s, g = o.size, o.grasps["handle"]
        origin = g.T_obj_grasp[:3, 3]
        assert o.mesh.contains(origin[None])[0] and closes_across_material(o.mesh, g)
        inner_x = origin[0] - 0.5 * s["handle_thickness_m"] - s["handle_gap_m"]
        hole = np.array(
            [
                [inner_x + f * s["handle_gap_m"], y, s["handle_center_z_m"]]
                for f in (0.3, 0.5, 0.7)
                for y in (-0.003, 0, 0.003)
            ]
        )
        assert not o.mesh.contains(hole).any() and not points_in_parts(o.collision_parts, hole).any()
        a, b = finger_points(g)
        assert not o.mesh.contains(np.stack([a, b])).any()
