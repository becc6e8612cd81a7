"""Mermaid diagrams of dvc.yaml: which artifacts each stage reads and writes, which code it depends on.

docs/architecture.md holds this script's output between its marker comments; a test runs
``--check`` so the page cannot drift from dvc.yaml. After editing dvc.yaml:

    python tools/stage_diagram.py --write docs/architecture.md
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- stage-diagram:begin -->", "<!-- stage-diagram:end -->"
CODE_PREFIXES = ("surfgrasp/", "stages/")
TRACES = "artifacts/traces/"


def _paths(entries: list) -> list[str]:
    """Plain paths of a deps/outs/metrics/plots list (entries may be {path: options})."""
    return [e if isinstance(e, str) else next(iter(e)) for e in entries or []]


ITEM = "{surface}"  # how a foreach stage's item (train's surface) is shown


def _item(path: str) -> str:
    return path.replace("${item}", ITEM)


def stages(dvc_yaml: Path) -> dict[str, dict[str, list[str]]]:
    """{stage: {"code", "reads", "writes"}}; a foreach stage is one entry ``name@<item>``."""
    spec = yaml.safe_load(dvc_yaml.read_text())["stages"]
    out = {}
    for name, st in spec.items():
        if "foreach" in st:
            name, st = f"{name}@{ITEM}", st["do"]
        deps = [_item(p) for p in _paths(st.get("deps"))]
        writes = [
            _item(p) for p in _paths(st.get("outs")) + _paths(st.get("metrics")) + _paths(st.get("plots"))
        ]
        out[name] = {
            "code": [p for p in deps if p.startswith(CODE_PREFIXES) and not p.startswith("stages/")],
            "reads": [p for p in deps if not p.startswith(CODE_PREFIXES)],
            "writes": [p for p in writes if not p.startswith(TRACES)],
        }
    return out


def _id(kind: str, path: str) -> str:
    return kind + "_" + re.sub(r"[^A-Za-z0-9]", "_", path)


def _written(read: str, written: list[str]) -> list[str]:
    """The stage outputs a read path stands for: itself, the outputs below a folder it names
    (transfer reads all of artifacts/models), or a foreach output it instantiates
    (report reads metrics/train_handle.json of metrics/train_{surface}.json)."""
    hits = []
    for w in written:
        pattern = re.escape(w).replace(re.escape(ITEM), "[^/]+")
        if read == w or w.startswith(read + "/") or re.fullmatch(pattern, read):
            hits.append(w)
    return hits or [read]


def data_diagram(st: dict[str, dict[str, list[str]]]) -> str:
    """Artifacts -> stage -> artifacts (Rerun traces left out: every stage writes one)."""
    written = [p for s in st.values() for p in s["writes"]]
    lines = ["flowchart LR"]
    nodes: dict[str, str] = {}
    edges: list[str] = []
    for name, s in st.items():
        lines.append(f'  {_id("s", name)}(["{name}"])')
        for p in dict.fromkeys(q for r in s["reads"] for q in _written(r, written)):
            nodes.setdefault(p, f'  {_id("a", p)}[("{p}")]')
            edges.append(f"  {_id('a', p)} --> {_id('s', name)}")
        for p in s["writes"]:
            nodes.setdefault(p, f'  {_id("a", p)}[("{p}")]')
            edges.append(f"  {_id('s', name)} --> {_id('a', p)}")
    return "\n".join(lines + list(nodes.values()) + edges)


def shared_code(st: dict[str, dict[str, list[str]]]) -> list[str]:
    """Code deps every stage has (drawn once as a note rather than an edge from each stage)."""
    common = set.intersection(*(set(s["code"]) for s in st.values()))
    return sorted(common)


def code_diagram(st: dict[str, dict[str, list[str]]]) -> str:
    """Stage -> the package modules and folders its dvc.yaml deps name (shared ones left out)."""
    shared = set(shared_code(st))
    lines = ["flowchart LR"]
    nodes: dict[str, str] = {}
    for name, s in st.items():
        lines.append(f'  {_id("s", name)}(["{name}"])')
        for p in s["code"]:
            if p not in shared:
                nodes.setdefault(_id("c", p), f'  {_id("c", p)}["{p}"]')
    lines += sorted(nodes.values())
    for name, s in st.items():
        lines += [f"  {_id('s', name)} --> {_id('c', p)}" for p in s["code"] if p not in shared]
    return "\n".join(lines)


def render(dvc_yaml: Path) -> str:
    st = stages(dvc_yaml)
    return "\n".join(
        [
            BEGIN,
            "Generated from dvc.yaml by `python tools/stage_diagram.py --write docs/architecture.md`.",
            "",
            "**Data flow**: the artifacts each stage reads (its non-code deps) and writes (outs, metrics and",
            "plots; every stage also writes `artifacts/traces/<stage>.rrd`).",
            "",
            "```mermaid",
            data_diagram(st),
            "```",
            "",
            "**Code**: the package modules and folders each stage depends on (its code deps besides its own",
            "`stages/<stage>.py`"
            + (
                f"; every stage also depends on {', '.join(f'`{p}`' for p in shared_code(st))})."
                if shared_code(st)
                else ")."
            ),
            "",
            "```mermaid",
            code_diagram(st),
            "```",
            END,
        ]
    )


def splice(page: str, block: str) -> str:
    if BEGIN not in page or END not in page:
        raise SystemExit(f"the page has no {BEGIN} ... {END} markers")
    head, rest = page.split(BEGIN, 1)
    return head + block + rest.split(END, 1)[1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dvc-yaml", type=Path, default=ROOT / "dvc.yaml")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--write", type=Path, metavar="PAGE", help="replace the diagram block in PAGE")
    mode.add_argument("--check", type=Path, metavar="PAGE", help="exit 1 when PAGE's block is stale")
    args = ap.parse_args(argv)
    block = render(args.dvc_yaml)
    if args.write:
        args.write.write_text(splice(args.write.read_text(), block))
    elif args.check:
        if splice(args.check.read_text(), block) != args.check.read_text():
            print(
                f"{args.check}: the stage diagram is stale; run python tools/stage_diagram.py "
                f"--write {args.check}",
                file=sys.stderr,
            )
            return 1
    else:
        print(block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
