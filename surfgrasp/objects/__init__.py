"""Procedural object families with expert grasps, external mesh import, and object I/O.

All geometry is in the canonical object frame O (docs/conventions.md), in metres.

Expert grasps (GraspSpec, gripper frame G: +z approach, +y closing), computed from each
generator's own geometry; opening = material width + 2 clearances (GraspParams):
- "handle", mug / cup / pitcher: approach -x (radially, toward the body) onto the outer bar, close along
  +y across the bar's width, origin at the bar's cross-section centre at the handle's
  mid-height.
- "handle", bag: approach -z (from above) onto the arched strap's apex, close along +y
  across the strap's width, origin at the bar centre at the apex.
- "rim", mug / cup / pitcher / bowl / headphones ear cup: approach -z of O (from above), close radially
  along x, origin at mid wall thickness ``rim_depth_m`` below the rim top; on the -x side
  for mugs (cups, pitchers) and bowls, on the +x cup's outer side for headphones.
- "cylinder", bottle / can / box / prim_cylinder / prim_cuboid: approach +x (from -x),
  close along y, origin on the axis (or ``side_reach_m`` past the near face for wide
  boxes) at ``cylinder_height_frac`` of the body height (below a bottle's shoulder).
Headphones lie flat: ear cups open side up, headband arc on the table toward +y.
Cups and pitchers are the mug generator (mug.py) with their own ranges (params.py): about
half and twice a mug's size. Handles are round, D-shaped, square or ear-shaped.

The package imports none of its modules (import them by name), so that `objects.params`
and `objects.spec` stay light for the config schema and the stages that only read objects.
"""
