"""The transfer settings chosen on the val split (stage `tune`), and how a row applies them.

Stage `tune` writes artifacts/tune/choices.json; stage `transfer` reads it, so every
choice below is made on val objects and none on test objects:

- ``patterns``: per Table 3 row, ``"ring"`` (the demo frame carried around the object's
  axis) or ``"location"`` (the object type's declared grasp location, ``grasp_location``
  of data/meshes/index.json, which `prepare` takes from ``data.prepare.grasp_locations``);
- ``surfaces``: per surface model, the fitting settings ``scale_prior`` (``anchor`` or
  ``measured``), ``sphere_radius`` and ``prune_keep`` (a file written before ``scale_prior``
  existed keeps ``transfer.fit.scale_prior``);
- ``row_fit``: per row, the fitting settings (``scale_prior``, ``sphere_radius``) in which the
  row differs from its surface, where val showed it needs its own (``tune.row_margin``;
  absent from older files: none);
- ``select``: per surface model, which kept candidate gives the grasp: ``best`` (the lowest
  fit error) or ``feasible`` (the lowest among those whose grasp passes transfer/feasibility.py;
  a surface absent, as in files written before it existed: ``transfer.select``);
- ``max_fit_error``: per surface model, the fit error above which ours gives no grasp (a
  surface absent from it: ``transfer.max_fit_error``; the models' errors are not comparable,
  so each has its own; a file of format /1 holds one number, read as every surface's);
- ``cloud_opening_surfaces``: the surfaces whose grasps open as wide as the cloud's material
  needs (transfer/opening.py), for every method but NOCS; the others keep each method's own
  opening (chosen on ours' val trials);
- ``nocs_cloud_opening_surfaces``: the same for NOCS, chosen on NOCS's own val trials.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from surfgrasp import io
from surfgrasp.training.config import ScalePrior
from surfgrasp.transfer.candidates import PATTERNS
from surfgrasp.transfer.config import Select, TransferConfig

FORMAT = "surfgrasp.tune.choices/2"
FORMAT_1 = "surfgrasp.tune.choices/1"  # one max_fit_error for every surface; still read
ROW_PATTERNS = ("ring", "location")
FIT_KEYS = ("scale_prior", "sphere_radius", "prune_keep")
ROW_FIT_KEYS = ("scale_prior", "sphere_radius")  # what a row may set apart from its surface
SCALE_PRIORS = tuple(p.value for p in ScalePrior)
SELECTS = tuple(x.value for x in Select)


class ChoicesError(ValueError):
    """artifacts/tune/choices.json is missing a field or holds a value that is not allowed."""


@dataclass
class Choices:
    patterns: dict[str, str] = field(default_factory=dict)  # row -> "ring" | "location"
    # surface -> {scale_prior, sphere_radius, prune_keep}
    surfaces: dict[str, dict] = field(default_factory=dict)
    # surface -> acceptance threshold (model units); a surface absent: transfer.max_fit_error
    max_fit_error: dict[str, float] = field(default_factory=dict)
    cloud_opening_surfaces: list[str] | None = None  # None: transfer.opening.surfaces
    nocs_cloud_opening_surfaces: list[str] | None = None  # None: transfer.opening.nocs_surfaces
    # row -> {scale_prior and/or sphere_radius} where the row differs from its surface
    row_fit: dict[str, dict] = field(default_factory=dict)
    # surface -> "best" | "feasible"; a surface absent: transfer.select
    select: dict[str, str] = field(default_factory=dict)

    def fit(self, row: str | None, surface: str) -> dict:
        """The fitting settings of ``row`` (None: an object of unknown type) on ``surface``:
        the surface's, with the row's own where it has them."""
        return {**self.surfaces.get(surface, {}), **(self.row_fit.get(row, {}) if row else {})}

    def threshold(self, surface: str) -> float | None:
        """The val-chosen ``max_fit_error`` of ``surface`` (None: transfer.max_fit_error)."""
        return self.max_fit_error.get(surface)

    def to_json(self) -> dict:
        return {
            "format": FORMAT,
            "patterns": dict(self.patterns),
            "surfaces": {s: dict(v) for s, v in self.surfaces.items()},
            "max_fit_error": dict(self.max_fit_error),
            "cloud_opening_surfaces": _list_or_none(self.cloud_opening_surfaces),
            "nocs_cloud_opening_surfaces": _list_or_none(self.nocs_cloud_opening_surfaces),
            "row_fit": {r: dict(v) for r, v in self.row_fit.items()},
            "select": dict(self.select),
        }


def _list_or_none(xs: list[str] | None) -> list[str] | None:
    return None if xs is None else list(xs)


def read_choices(path: Path) -> Choices:
    """Load and check choices.json (a ChoicesError names the file and the bad value)."""
    d = io.read_json(path)
    if d.get("format") not in (FORMAT, FORMAT_1):
        raise ChoicesError(f"{path}: format {d.get('format')!r}, expected {FORMAT!r}")
    for row, p in d.get("patterns", {}).items():
        if p not in ROW_PATTERNS:
            raise ChoicesError(f"{path}: row {row!r} pattern {p!r}; allowed: {', '.join(ROW_PATTERNS)}")
    for surface, fit in d.get("surfaces", {}).items():
        _check_fit(path, f"surface {surface!r}", fit, FIT_KEYS)
    for row, fit in d.get("row_fit", {}).items():
        _check_fit(path, f"row {row!r}", fit, ROW_FIT_KEYS)
    m = d.get("max_fit_error")
    if d["format"] == FORMAT_1 and m is not None:
        m = {s: m for s in d.get("surfaces", {})}
    if m is None:
        m = {}
    if not isinstance(m, dict) or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in m.values()
    ):
        raise ChoicesError(f"{path}: max_fit_error {m!r}; expected surface -> a positive number")
    select = d.get("select", {})
    if not isinstance(select, dict) or not all(v in SELECTS for v in select.values()):
        raise ChoicesError(f"{path}: select {select!r}; expected surface -> one of {', '.join(SELECTS)}")
    openings = {}
    for key in ("cloud_opening_surfaces", "nocs_cloud_opening_surfaces"):
        v = d.get(key)
        if v is not None and not (isinstance(v, list) and all(isinstance(x, str) for x in v)):
            raise ChoicesError(f"{path}: {key} {v!r}; expected a list of surface names or null")
        openings[key] = v
    return Choices(
        dict(d.get("patterns", {})),
        {s: dict(v) for s, v in d.get("surfaces", {}).items()},
        {str(k): float(v) for k, v in m.items()},
        **openings,
        row_fit={r: dict(v) for r, v in d.get("row_fit", {}).items()},
        select={str(k): str(v) for k, v in select.items()},
    )


def _check_fit(path: Path, owner: str, fit: dict, allowed: tuple[str, ...]) -> None:
    """A ChoicesError unless ``fit`` sets only ``allowed`` keys to allowed values."""
    bad = set(fit) - set(allowed)
    if bad:
        raise ChoicesError(f"{path}: {owner} sets {sorted(bad)}; allowed: {', '.join(allowed)}")
    prior = fit.get("scale_prior")
    if prior is not None and prior not in SCALE_PRIORS:
        raise ChoicesError(f"{path}: {owner} scale_prior {prior!r}; allowed: {', '.join(SCALE_PRIORS)}")
    radius = fit.get("sphere_radius")
    if radius is not None and not (isinstance(radius, (int, float)) and radius > 0):
        raise ChoicesError(f"{path}: {owner} sphere_radius {radius!r}; expected a positive number")


def resolve_pattern(choice: str, grasp_location: str) -> str:
    """The candidate pattern of one object: its type's declared location, or the ring."""
    if choice == "ring":
        return "ring"
    if choice != "location":
        raise ChoicesError(f"row pattern {choice!r}; allowed: {', '.join(ROW_PATTERNS)}")
    if grasp_location not in PATTERNS:
        raise ChoicesError(
            f"grasp location {grasp_location!r} of the object's type; allowed: {', '.join(PATTERNS)}"
        )
    return grasp_location


def object_config(
    cfg: TransferConfig,
    pattern: str,
    fit: dict,
    max_fit_error: float | None,
    cloud_opening_surfaces: list[str] | None = None,
    nocs_cloud_opening_surfaces: list[str] | None = None,
    select: str | None = None,
) -> TransferConfig:
    """``cfg`` with one candidate pattern, fitting overrides, threshold, opening rules and
    candidate read-out applied (None: as configured)."""
    fit = {k: ScalePrior(v) if k == "scale_prior" else v for k, v in fit.items() if v is not None}
    opening = cfg.opening
    if cloud_opening_surfaces is not None:
        opening = replace(opening, surfaces=list(cloud_opening_surfaces))
    if nocs_cloud_opening_surfaces is not None:
        opening = replace(opening, nocs_surfaces=list(nocs_cloud_opening_surfaces))
    return replace(
        cfg,
        candidates=replace(cfg.candidates, pattern=pattern),
        fit=replace(cfg.fit, **fit),
        max_fit_error=cfg.max_fit_error if max_fit_error is None else max_fit_error,
        opening=opening,
        select=cfg.select if select is None else Select(select),
    )


def chosen_config(
    cfg: TransferConfig, choices: Choices, row: str, surface: str, grasp_location: str
) -> TransferConfig:
    """The transfer config of one object of ``row`` under the val choices."""
    pattern = resolve_pattern(choices.patterns.get(row, "ring"), grasp_location)
    return object_config(
        cfg,
        pattern,
        choices.fit(row, surface),
        choices.threshold(surface),
        choices.cloud_opening_surfaces,
        choices.nocs_cloud_opening_surfaces,
        choices.select.get(surface),
    )


def ring_config(cfg: TransferConfig) -> TransferConfig:
    """Ablation ``ours-ring``: the ring for every row and ``transfer.fit`` and
    ``transfer.select`` as configured."""
    return object_config(cfg, "ring", {}, None)


def surface_config(cfg: TransferConfig, choices: Choices, surface: str) -> TransferConfig:
    """The config of one surface on an object of unknown type (``--surface auto``, stage
    `auto`): the ring, and the surface's fitting settings, threshold and opening rule as
    chosen on val (all per surface, none per row)."""
    return object_config(
        cfg,
        "ring",
        choices.fit(None, surface),
        choices.threshold(surface),
        choices.cloud_opening_surfaces,
        select=choices.select.get(surface),
    )
