"""Family registry and the seeded ``generate_object`` entry point."""

from __future__ import annotations

import numpy as np

from .bag import make_bag
from .bottle import make_bottle
from .bowl import make_bowl
from .headphones import make_headphones
from .meshing import clean_boolean_output, mesh_problems
from .mug import make_mug
from .params import FamilyParams
from .solids import make_box, make_can, make_prim_cuboid, make_prim_cylinder
from .spec import ObjectModel

_MAKERS = {
    "mug": make_mug,
    "bowl": make_bowl,
    "bottle": make_bottle,
    "can": make_can,
    "box": make_box,
    "bag": make_bag,
    "headphones": make_headphones,
    "prim_cylinder": make_prim_cylinder,
    "prim_cuboid": make_prim_cuboid,
    # mugs at other sizes (objects/params.py _cup_params, _pitcher_params); last, so that the
    # families before them keep their order
    "cup": make_mug,
    "pitcher": make_mug,
}
FAMILIES: tuple[str, ...] = tuple(_MAKERS)


def generate_object(
    family: str, seed: int, params: FamilyParams | None = None, name: str | None = None
) -> ObjectModel:
    """Deterministic object of a family for a seed, in the canonical frame O (metres).

    The only randomness is ``numpy.random.default_rng(seed)``; the same seed and params
    give the same mesh, parts and grasps. Raises ValueError for an unknown family and
    RuntimeError if the generated mesh is not a clean single solid.
    """
    if family not in _MAKERS:
        raise ValueError(f"unknown object family {family!r}; known families: {', '.join(FAMILIES)}")
    params = params or FamilyParams()
    rng = np.random.default_rng(seed)
    build = _MAKERS[family](rng, getattr(params, family), params.grasp, params.collision)
    mesh = clean_boolean_output(build.mesh)
    problems = mesh_problems(mesh)
    if problems:
        raise RuntimeError(f"{family} seed {seed}: generated mesh is invalid: {'; '.join(problems)}")
    size = {k: float(v) for k, v in build.size.items()}
    lo, hi = mesh.bounds
    size.update(
        extent_x_m=float(hi[0] - lo[0]), extent_y_m=float(hi[1] - lo[1]), extent_z_m=float(hi[2] - lo[2])
    )
    return ObjectModel(
        name=name or f"{family}_{seed:04d}",
        family=family,
        seed=int(seed),
        mesh=mesh,
        collision_parts=build.collision_parts,
        grasps=build.grasps,
        size=size,
        repairs=[],
    )
