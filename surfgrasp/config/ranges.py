"""Allowed ranges of numeric config fields, declared next to each field.

A field declared with one of the helpers below carries its range in the dataclass field's
metadata; :func:`check_ranges` walks a typed config and reports the first value outside
its range as one line naming the dotted key, the value and the range, e.g.
``data.prepare.counts.mug.train = -3: must be >= 0``. Every range also excludes NaN and
infinities. A list field's range applies to each element; a ``pair`` is ``[low, high]``
with ``low <= high``. Standard library only: every config module uses it.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from dataclasses import dataclass
from typing import Any

# omegaconf.MISSING (the literal OmegaConf reads as "no value yet"); spelt out so that this
# module, and the stdlib-only config modules using it (config/inputs.py), import no library.
MISSING: Any = "???"


@dataclass(frozen=True)
class Range:
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None

    def __str__(self) -> str:
        low = f"[{self.ge:g}" if self.ge is not None else f"({self.gt:g}" if self.gt is not None else None
        high = f"{self.le:g}]" if self.le is not None else f"{self.lt:g})" if self.lt is not None else None
        if low and high:
            return f"in {low}, {high}"
        if low:
            return (">= " if low[0] == "[" else "> ") + low[1:]
        if high:
            return ("<= " if high[-1] == "]" else "< ") + high[:-1]
        return "a finite number"

    def holds(self, value: float) -> bool:
        v = float(value)
        return (
            math.isfinite(v)
            and (self.ge is None or v >= self.ge)
            and (self.gt is None or v > self.gt)
            and (self.le is None or v <= self.le)
            and (self.lt is None or v < self.lt)
        )


def ranged(
    default: Any = MISSING,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    factory: Any = None,
    pair: bool = False,
) -> Any:
    """A dataclass field with an allowed range; ``factory`` for list defaults."""
    meta = {"range": Range(ge, gt, le, lt), "pair": pair}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def nonneg(default: Any = MISSING, **kw: Any) -> Any:
    """Counts, seeds, steps where 0 means "none" or "off": >= 0."""
    return ranged(default, ge=0, **kw)


def at_least(bound: float, default: Any = MISSING, **kw: Any) -> Any:
    return ranged(default, ge=bound, **kw)


def positive(default: Any = MISSING, **kw: Any) -> Any:
    """Lengths, times, rates, weights that must not vanish: > 0."""
    return ranged(default, gt=0, **kw)


def fraction(default: Any = MISSING, **kw: Any) -> Any:
    """Probabilities and fractions: in [0, 1]."""
    return ranged(default, ge=0, le=1, **kw)


def finite(default: Any = MISSING, **kw: Any) -> Any:
    """Signed quantities (angles, offsets): any finite number."""
    return ranged(default, **kw)


# A name that becomes a file or folder name (objects, anchors, sources): letters, digits,
# '_', '-' and '.', not starting with '.', so it names one entry inside its folder.
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,127}")


def name_error(key: str, value: Any) -> str | None:
    """One line when ``value`` is not a name that stays inside its folder (None if it is)."""
    if isinstance(value, str) and NAME_PATTERN.fullmatch(value) and ".." not in value:
        return None
    return (
        f"{key} = {value!r}: must be a name of letters, digits, '_', '-' and '.' (at most 128, "
        "not starting with '.', no '..'): it becomes a file name"
    )


def _numeric(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def range_errors(cfg: Any, prefix: str = "") -> list[str]:
    """One line per value outside its declared range, in field order."""
    out: list[str] = []
    if dataclasses.is_dataclass(cfg):
        for f in dataclasses.fields(cfg):
            value = getattr(cfg, f.name)
            key = f"{prefix}{f.name}"
            rng: Range | None = f.metadata.get("range")
            if rng is not None and value is not None:
                items = list(enumerate(value)) if isinstance(value, list) else [(None, value)]
                for i, v in items:
                    name = key if i is None else f"{key}[{i}]"
                    if _numeric(v) and not rng.holds(v):
                        out.append(f"{name} = {v!r}: must be {rng}")
                if f.metadata.get("pair") and isinstance(value, list):
                    if len(value) != 2:
                        out.append(f"{key} = {value!r}: must be a [low, high] pair")
                    elif all(_numeric(v) for v in value) and value[0] > value[1]:
                        out.append(f"{key} = {value!r}: must be [low, high] with low <= high")
            out.extend(range_errors(value, f"{key}."))
        # relations between fields (min < max, names): the dataclass's own config_errors
        relations = getattr(cfg, "config_errors", None)
        if callable(relations):
            out.extend(f"{prefix}{line}" for line in relations())
    elif isinstance(cfg, dict):
        for k, v in cfg.items():
            out.extend(range_errors(v, f"{prefix}{k}."))
    elif isinstance(cfg, list):
        for i, v in enumerate(cfg):
            if dataclasses.is_dataclass(v):
                out.extend(range_errors(v, f"{prefix[:-1]}[{i}]."))
    return out


def unranged_fields(schema: type, prefix: str = "") -> list[str]:
    """Numeric fields (int, float, list of them) of a dataclass tree that declare no range."""
    out: list[str] = []
    hints = typing.get_type_hints(schema)
    for f in dataclasses.fields(schema):
        tp = hints[f.name]
        key = f"{prefix}{f.name}"
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        optional = typing.get_origin(tp) in (typing.Union, types.UnionType) and len(args) == 1
        base = args[0] if optional else tp
        origin, inner = typing.get_origin(base), typing.get_args(base)
        if dataclasses.is_dataclass(base):
            out.extend(unranged_fields(base, f"{key}."))
        elif origin is dict and inner and dataclasses.is_dataclass(inner[1]):
            out.extend(unranged_fields(inner[1], f"{key}.<name>."))
        elif origin is list and inner and dataclasses.is_dataclass(inner[0]):
            out.extend(unranged_fields(inner[0], f"{key}[i]."))
        elif (
            base in (int, float) or (origin is list and inner and inner[0] in (int, float))
        ) and "range" not in f.metadata:
            out.append(key)
    return out
