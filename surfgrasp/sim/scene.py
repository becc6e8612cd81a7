"""A context-managed PyBullet DIRECT client with a table and one object.

Every PyBullet call passes this client's id, so several scenes (and test processes) never
share the global default client. Poses follow docs/conventions.md: 4x4 T_a_b matrices;
PyBullet's xyzw quaternions are converted in poses.py.
"""

import hashlib
import os
import tempfile
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Self

import numpy as np
import pybullet as p
import trimesh
from scipy.spatial.transform import Rotation

from surfgrasp.geometry.transforms import yaw_T
from surfgrasp.sim.config import SimConfig
from surfgrasp.sim.poses import from_pb, inv, to_pb, trans


@dataclass
class SimObject:
    """Geometry of an object in its canonical frame O (metres; bottom at z=0, z up).

    mesh: visual surface (rendered by the camera, may be open/concave).
    collision_parts: convex pieces; each becomes one convex collision shape, so concave
    objects (mug cavities, handle holes) stay open.
    """

    mesh: trimesh.Trimesh
    collision_parts: list[trimesh.Trimesh]
    name: str = "object"
    family: str = ""
    """Object family: its material (SimConfig.materials); "" for none."""


def as_sim_object(obj) -> SimObject:
    """Accept a SimObject, anything with .mesh and .collision_parts (objects.ObjectModel),
    or a (mesh, parts) tuple."""
    if isinstance(obj, SimObject):
        return obj
    if isinstance(obj, tuple):
        return SimObject(obj[0], list(obj[1]))
    return SimObject(
        obj.mesh, list(obj.collision_parts), getattr(obj, "name", "object"), getattr(obj, "family", "")
    )


@dataclass(frozen=True)
class Dynamics:
    """An object's mass and friction in one trial (drawn by :func:`draw_dynamics`)."""

    mass_kg: float
    lateral_friction: float
    density_kg_m3: float | None = None
    """The drawn density; None where the family has no material (fixed mass)."""


def draw_dynamics(cfg: SimConfig, obj, rng: np.random.Generator | None = None) -> Dynamics:
    """Mass (mesh volume x a density drawn from the family's range, or the fixed
    ``object_mass_kg``) and friction (uniform in ``object_friction``) of one trial.
    ``rng`` None takes each range's midpoint (the scan, which no grasp touches)."""
    o = as_sim_object(obj)

    def draw(lo: float, hi: float) -> float:
        return float(0.5 * (lo + hi) if rng is None else rng.uniform(lo, hi))

    friction = draw(*cfg.object_friction)
    material = cfg.materials.get(o.family) if cfg.weigh_by_material else None
    if material is None:
        return Dynamics(float(cfg.object_mass_kg), friction)
    density = draw(*material.density_kg_m3)
    volume = abs(float(o.mesh.volume))
    if not np.isfinite(volume) or volume <= 0:
        raise ValueError(f"object {o.name}: mesh volume {volume!r} m^3, cannot weigh it")
    return Dynamics(volume * density, friction, density)


def mass_properties(parts: list[trimesh.Trimesh], mass_kg: float) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass (3,) in O and inertia tensor (3, 3) about it (kg m^2) of the union of
    convex parts with uniform density (overlaps count twice; parts barely overlap)."""
    vols = np.array([max(abs(pt.volume), 1e-12) for pt in parts])
    density = mass_kg / vols.sum()
    coms = np.array([pt.convex_hull.center_mass for pt in parts])
    com = (vols[:, None] * coms).sum(0) / vols.sum()
    inertia = np.zeros((3, 3))
    for pt, v, c in zip(parts, vols, coms):
        hull = pt.convex_hull
        hull.density = density
        d = c - com
        # Parallel-axis theorem moves each part's inertia to the common centre of mass.
        inertia += hull.moment_inertia + density * v * (d @ d * np.eye(3) - np.outer(d, d))
    return com, inertia


def _inertial_xml(com: np.ndarray, inertia: np.ndarray, mass_kg: float) -> str:
    """URDF <inertial> in principal axes (Bullet uses only the diagonal)."""
    off_diag = inertia - np.diag(np.diag(inertia))
    if np.abs(off_diag).max() <= 1e-6 * np.trace(inertia):
        ev, rpy = np.diag(inertia), np.zeros(3)
    else:
        ev, evecs = np.linalg.eigh(inertia)
        if np.linalg.det(evecs) < 0:
            evecs[:, 0] *= -1
        with warnings.catch_warnings():
            # Gimbal lock only makes the Euler triple non-unique, still a valid rotation.
            warnings.simplefilter("ignore", UserWarning)
            rpy = Rotation.from_matrix(evecs).as_euler("xyz")
    ev = np.maximum(ev, 1e-9)
    return (
        f'<inertial><origin xyz="{com[0]:.9g} {com[1]:.9g} {com[2]:.9g}" '
        f'rpy="{rpy[0]:.9g} {rpy[1]:.9g} {rpy[2]:.9g}"/><mass value="{mass_kg:.9g}"/>'
        f'<inertia ixx="{ev[0]:.9g}" iyy="{ev[1]:.9g}" izz="{ev[2]:.9g}" '
        'ixy="0" ixz="0" iyz="0"/></inertial>'
    )


def obj_text(mesh: trimesh.Trimesh) -> str:
    """Minimal OBJ (vertices and triangles only); ~10x faster than trimesh's exporter,
    which dominated the load time of objects with ~100 convex parts."""
    v = "".join("v {:.9g} {:.9g} {:.9g}\n".format(*tuple(r)) for r in mesh.vertices.tolist())
    f = "".join(f"f {a} {b} {c}\n" for a, b, c in (mesh.faces + 1).tolist())
    return v + f


def _mesh_files(obj: SimObject) -> tuple[dict[str, str], np.ndarray, np.ndarray]:
    """The object's OBJ texts (``visual.obj``, ``part_<i>.obj``), centre of mass and
    inertia per kilogram: everything of its URDF but the mass."""
    files = {"visual.obj": obj_text(obj.mesh)}
    for i, part in enumerate(obj.collision_parts):
        files[f"part_{i}.obj"] = obj_text(part)
    com, inertia = mass_properties(obj.collision_parts, 1.0)
    return files, com, inertia


def _urdf_text(obj: SimObject, com: np.ndarray, inertia_per_kg: np.ndarray, mass_kg: float) -> str:
    """One-link URDF, one collision element per convex part; the link frame is O."""
    cols = [
        f'<collision><geometry><mesh filename="part_{i}.obj"/></geometry></collision>'
        for i in range(len(obj.collision_parts))
    ]
    # One element per line: Bullet's URDF reader splits lines longer than its ~8 kB line
    # buffer, so a one-line URDF with >~120 collision parts fails to parse
    # (XML_ERROR_PARSING_ATTRIBUTE), e.g. headphones with 142 parts.
    inertial = _inertial_xml(com, inertia_per_kg * mass_kg, mass_kg)
    return "\n".join(
        [
            f'<robot name="{obj.name}"><link name="base">{inertial}',
            '<visual><geometry><mesh filename="visual.obj"/></geometry></visual>',
            *cols,
            "</link></robot>",
            "",
        ]
    )


def object_files(obj: SimObject, mass_kg: float) -> dict[str, str]:
    """The files of the object's URDF: ``visual.obj``, ``part_<i>.obj`` and ``object.urdf``."""
    files, com, inertia = _mesh_files(obj)
    return {**files, "object.urdf": _urdf_text(obj, com, inertia, mass_kg)}


# Per process: the OBJ texts and mass properties of the objects loaded last, keyed by their
# geometry (the mass is drawn per trial and scales the inertia only). Every lift trial starts
# a fresh client and loads its object again; formatting the OBJ text and the mass
# properties was about a third of a trial's time.
_FILES_CACHE: dict[bytes, tuple[dict[str, str], np.ndarray, np.ndarray]] = {}
_FILES_CACHE_SIZE = 32


def _geometry_key(obj: SimObject) -> bytes:
    h = hashlib.blake2b(digest_size=16)
    h.update(f"{obj.name}|{len(obj.collision_parts)}".encode())
    for m in [obj.mesh, *obj.collision_parts]:
        for a in (m.vertices, m.faces):
            arr = np.ascontiguousarray(a)
            h.update(f"{arr.dtype}{arr.shape}".encode())
            h.update(arr.tobytes())
    return h.digest()


def write_object_urdf(obj: SimObject, mass_kg: float, folder: Path) -> Path:
    """Write the object's OBJ files and URDF into ``folder`` (the OBJ texts and mass
    properties cached per process by geometry); returns the URDF path."""
    key = _geometry_key(obj)
    cached = _FILES_CACHE.get(key)
    if cached is None:
        cached = _mesh_files(obj)
        if len(_FILES_CACHE) >= _FILES_CACHE_SIZE:
            _FILES_CACHE.pop(next(iter(_FILES_CACHE)))
        _FILES_CACHE[key] = cached
    files, com, inertia = cached
    for name, text in files.items():
        (folder / name).write_text(text)
    (folder / "object.urdf").write_text(_urdf_text(obj, com, inertia, mass_kg))
    return folder / "object.urdf"


@dataclass
class Scene:
    """PyBullet DIRECT client with gravity and a table; use as a context manager."""

    cfg: SimConfig = field(default_factory=SimConfig)
    cid: int = -1
    table_id: int = -1
    tmpdir: tempfile.TemporaryDirectory | None = None
    steps_done: int = 0
    on_step: Callable[[int], None] | None = None
    """Called with the step count after every step (trajectory recording)."""

    def __enter__(self) -> Self:
        self.cid = p.connect(p.DIRECT)
        self.tmpdir = tempfile.TemporaryDirectory(prefix="surfgrasp_sim_")
        c = self.cfg
        p.resetSimulation(physicsClientId=self.cid)
        p.setPhysicsEngineParameter(
            fixedTimeStep=c.time_step_s,
            numSolverIterations=c.solver_iterations,
            numSubSteps=0,
            deterministicOverlappingPairs=1,
            physicsClientId=self.cid,
        )
        p.setGravity(0, 0, -c.gravity_mps2, physicsClientId=self.cid)
        self.table_id = self._make_table()
        return self

    def __exit__(self, *exc) -> None:
        p.disconnect(physicsClientId=self.cid)
        self.tmpdir.cleanup()

    @property
    def folder(self) -> Path:
        """Per-scene temporary folder for generated OBJ/URDF files."""
        return Path(self.tmpdir.name)

    def _make_table(self) -> int:
        c = self.cfg
        half = [c.table_half_extent_m, c.table_half_extent_m, c.table_thickness_m / 2]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.cid)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.cid)
        body = p.createMultiBody(0, col, vis, [0, 0, c.table_height_m - half[2]], physicsClientId=self.cid)
        p.changeDynamics(body, -1, lateralFriction=c.table_lateral_friction, physicsClientId=self.cid)
        return body

    def step(self, n: int = 1) -> None:
        """Advance the simulation by n fixed time steps (calling ``on_step`` after each)."""
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.cid)
            self.steps_done += 1
            if self.on_step is not None:
                self.on_step(self.steps_done)

    def load_object(self, obj, T_W_O: np.ndarray, dynamics: Dynamics | None = None) -> int:
        """Load an object (see as_sim_object) with its link frame O at T_W_O; returns the
        body id. Mass and friction from ``dynamics`` (default: :func:`draw_dynamics`'s
        midpoints), damping from the config."""
        obj = as_sim_object(obj)
        dyn = dynamics or draw_dynamics(self.cfg, obj)
        folder = self.folder / f"obj_{len(os.listdir(self.folder))}"
        folder.mkdir()
        urdf = write_object_urdf(obj, dyn.mass_kg, folder)
        body = p.loadURDF(str(urdf), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=self.cid)
        c = self.cfg
        p.changeDynamics(
            body,
            -1,
            lateralFriction=dyn.lateral_friction,
            spinningFriction=c.object_spinning_friction,
            rollingFriction=c.object_rolling_friction,
            linearDamping=c.object_linear_damping,
            angularDamping=c.object_angular_damping,
            physicsClientId=self.cid,
        )
        self.set_pose(body, T_W_O)
        return body

    def _T_O_inertial(self, body: int) -> np.ndarray:
        info = p.getDynamicsInfo(body, -1, physicsClientId=self.cid)
        return from_pb(info[3], info[4])

    def pose(self, body: int) -> np.ndarray:
        """T_W_O of a body's link frame. PyBullet reports the base's inertial frame, so the
        URDF inertial offset is undone here."""
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.cid)
        return from_pb(pos, orn) @ inv(self._T_O_inertial(body))

    def set_pose(self, body: int, T_W_O: np.ndarray) -> None:
        """Teleport a body's link frame to T_W_O (zero velocity)."""
        pos, orn = to_pb(T_W_O @ self._T_O_inertial(body))
        p.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=self.cid)
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.cid)

    def place_upright(
        self, obj, yaw_rad: float, rng: np.random.Generator | None = None, dynamics: Dynamics | None = None
    ) -> int:
        """Load the object upright at a yaw about +z at the table centre (plus a seeded
        jitter, see SimConfig.placement_jitter_m), drop it from drop_height_m and settle."""
        c = self.cfg
        xy = np.zeros(2)
        if c.placement_jitter_m > 0 and rng is not None:
            xy = rng.normal(0.0, c.placement_jitter_m, 2)
        T = trans(xy[0], xy[1], c.table_height_m + c.drop_height_m) @ yaw_T(yaw_rad)
        body = self.load_object(obj, T, dynamics)
        self.settle(body)
        return body

    def settle(self, body: int) -> int:
        """Step until the body's speeds are below the thresholds (at most settle_max_steps);
        returns the number of steps taken."""
        c = self.cfg
        for i in range(c.settle_max_steps):
            self.step()
            v, w = p.getBaseVelocity(body, physicsClientId=self.cid)
            # A few steps first: right after the drop the object is still at rest.
            if (
                i > 10
                and np.linalg.norm(v) < c.settle_lin_vel_mps
                and np.linalg.norm(w) < c.settle_ang_vel_rps
            ):
                return i + 1
        return c.settle_max_steps
