"""The import structure: every module a stage imports is one of its dvc.yaml deps, and the
package has no import cycle. Both are read off the source with ``ast``, so they hold for
function-level imports too, and they run without importing anything."""

from __future__ import annotations

import ast
from collections import deque
from pathlib import Path

import pytest
import yaml
from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "surfgrasp"

# Code a stage runs that can never change what the stage writes to its outs, so it need not
# be (and is not) a dep: editing it must not rerun the pipeline. Modules reached through an
# exempt one are still checked. Package __init__.py files holding only a docstring are
# exempt as well (the test checks that they hold nothing else).
EXEMPT = {
    # MLflow runs and Rerun traces: logs about a run. A trace file is a declared output so
    # that DVC caches it with the run, but no stage reads one and no result depends on it.
    "surfgrasp/tracking/": "logging: MLflow runs and Rerun traces, read by no stage",
    # Loads params.yaml, opens the run and the trace, times the stage: around the work.
    "surfgrasp/pipeline/session.py": "stage set-up: params, run, trace, wall time",
    # Crash hygiene around the work (docs/faults.md): removes a killed run's temporaries,
    # turns SIGTERM into an exception; and the owner (pid, host) that temporaries' names carry.
    "surfgrasp/hygiene.py": "stage set-up: a killed run's leftovers, signals",
    "surfgrasp/owner.py": "names the owner of temporaries and runs; no output holds it",
    # Thread counts from the machine's cores (issue 39), set by the session and the pools: as
    # torch's default was before, untracked; a count a result depends on is a config param.
    "surfgrasp/threads.py": "stage set-up: torch and BLAS thread counts from the cores",
    # The typed view of params.yaml. A stage's values come from params.yaml, which DVC
    # tracks per key (the stage's `params`); no schema default reaches a stage
    # (test_params_yaml_spells_out_every_schema_field), so editing a schema changes no result.
    "surfgrasp/config/": "the schema and composition of params.yaml, tracked as DVC params",
    # The config dataclasses of the packages, reached from every stage through the schema
    # (same argument). A stage that runs the package's code lists the package anyway.
    "surfgrasp/models/config.py": "config dataclasses: values from params.yaml",
    "surfgrasp/training/config.py": "config dataclasses: values from params.yaml",
    "surfgrasp/sim/config.py": "config dataclasses: values from params.yaml",
    "surfgrasp/transfer/config.py": "config dataclasses: values from params.yaml",
    "surfgrasp/objects/params.py": "config dataclasses: values from params.yaml",
    "surfgrasp/ndf/config.py": "config dataclasses: values from params.yaml",
    "surfgrasp/objects/import_config.py": "config dataclasses: values from params.yaml",
    "surfgrasp/perception/config.py": "config dataclasses: values from params.yaml",
}


def _module_file(name: str) -> Path | None:
    """The file of dotted module ``name`` inside surfgrasp/, or None."""
    parts = name.split(".")
    if parts[0] != "surfgrasp":
        return None
    base = ROOT.joinpath(*parts)
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    return None


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _with_parents(name: str) -> list[str]:
    """Importing a.b.c runs a/__init__, a/b/__init__ and a/b/c."""
    parts = name.split(".")
    return [".".join(parts[: i + 1]) for i in range(len(parts))]


def imports_of(path: Path) -> set[Path]:
    """Files inside surfgrasp/ that importing ``path`` runs directly (any import statement in
    the file, module-level or inside a function), parent packages included."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    own = _module_name(path) if path.is_relative_to(SRC) else ""
    package = own if path.name == "__init__.py" else own.rpartition(".")[0]
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base_parts = package.split(".")
                base_parts = base_parts[: len(base_parts) - (node.level - 1)]
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            names.add(base)
            # `from pkg import mod` imports the submodule pkg.mod when there is one.
            names.update(f"{base}.{a.name}" for a in node.names if _module_file(f"{base}.{a.name}"))
    files = set()
    for name in names:
        for dotted in _with_parents(name):
            file = _module_file(dotted)
            if file is not None and file != path:
                files.add(file)
    return files


def closure(start: Path) -> dict[Path, Path | None]:
    """Every surfgrasp/ file importing ``start`` runs, mapped to the file that imports it."""
    parent: dict[Path, Path | None] = {start: None}
    todo = deque([start])
    while todo:
        here = todo.popleft()
        for dep in sorted(imports_of(here)):
            if dep not in parent:
                parent[dep] = here
                todo.append(dep)
    return parent


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _docstring_only(path: Path) -> bool:
    body = ast.parse(path.read_text(encoding="utf-8")).body
    return all(
        isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant) and isinstance(n.value.value, str)
        for n in body
    )


def exempt(path: Path) -> bool:
    rel = _rel(path)
    if path.name == "__init__.py" and _docstring_only(path):
        return True
    return any(rel == e or (e.endswith("/") and rel.startswith(e)) for e in EXEMPT)


def stages() -> list[tuple[str, Path, list[str]]]:
    """(stage name, its script, its deps) for every dvc.yaml stage, foreach stages expanded."""
    spec = yaml.safe_load((ROOT / "dvc.yaml").read_text(encoding="utf-8"))["stages"]
    out = []
    for name, stage in spec.items():
        variants = [(name, stage, None)]
        if "foreach" in stage:
            variants = [(f"{name}@{item}", stage["do"], item) for item in stage["foreach"]]
        for full, body, item in variants:
            cmd = body["cmd"] if item is None else body["cmd"].replace("${item}", str(item))
            deps = [
                str(d) if item is None else str(d).replace("${item}", str(item)) for d in body.get("deps", [])
            ]
            script = next(w for w in cmd.split() if w.startswith("stages/") and w.endswith(".py"))
            out.append((full, ROOT / script, deps))
    return out


def _covered(rel: str, deps: list[str]) -> bool:
    return any(rel == d or rel.startswith(d.rstrip("/") + "/") for d in deps)


def _chain(path: Path, parent: dict[Path, Path | None]) -> str:
    chain = []
    node: Path | None = path
    while node is not None:
        chain.append(_rel(node))
        node = parent[node]
    return " <- ".join(chain)


@pytest.mark.parametrize("stage, script, deps", stages(), ids=[s[0] for s in stages()])
def test_stage_deps_cover_every_module_it_imports(stage, script, deps):
    assert script.is_file(), f"{stage}: {script} does not exist"
    assert _rel(script) in deps, f"{stage}: its script {_rel(script)} is not among its deps"
    parent = closure(script)
    missing = [p for p in parent if p != script and not exempt(p) and not _covered(_rel(p), deps)]
    assert not missing, f"stage {stage}: dvc.yaml deps do not cover\n" + "\n".join(
        f"  {_rel(p)} (imported via {_chain(p, parent)})" for p in missing
    )


def test_closure_follows_function_level_and_relative_imports():
    """Known answers: train reaches the trainer (module level), guard_checkpoints' function-level
    import of tracking, and objects' relative imports are resolved."""
    train = {_rel(p) for p in closure(ROOT / "stages" / "train.py")}
    assert "surfgrasp/training/local_trainer.py" in train
    assert "surfgrasp/tracking/mlflow_run.py" in train
    prepare = {_rel(p) for p in closure(ROOT / "stages" / "prepare.py")}
    assert "surfgrasp/objects/collision.py" in prepare  # `from . import collision as col`
    assert not any(
        p.startswith("surfgrasp/models/")
        and p != "surfgrasp/models/config.py"
        and p != "surfgrasp/models/__init__.py"
        for p in prepare
    ), "prepare reaches the model"
    light_sim = ("surfgrasp/sim/config.py", "surfgrasp/sim/__init__.py")
    assert not any(p.startswith("surfgrasp/sim/") and p not in light_sim for p in prepare), (
        "prepare reaches the simulator"
    )


def test_the_deps_check_fails_on_an_uncovered_import():
    """The check can fail: prepare's deps without the objects package miss its modules."""
    script = ROOT / "stages" / "prepare.py"
    deps = ["stages/prepare.py", "surfgrasp/pipeline/prepare.py"]
    parent = closure(script)
    missing = {_rel(p) for p in parent if p != script and not exempt(p) and not _covered(_rel(p), deps)}
    assert "surfgrasp/objects/registry.py" in missing


def test_exempt_entries_exist_and_light_packages_stay_light():
    for entry in EXEMPT:
        assert (ROOT / entry).exists(), f"EXEMPT names {entry}, which does not exist"
    heavy = ("torch", "pybullet", "open3d", "trimesh")
    for entry in [e for e in EXEMPT if e.endswith(("config.py", "params.py"))] + [
        "surfgrasp/config/schema.py",
        "surfgrasp/artifacts.py",
    ]:
        tree = ast.parse((ROOT / entry).read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            mods = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            for m in mods:
                assert m.split(".")[0] not in heavy, f"{entry} imports {m}: config and artifacts stay light"
    schema_closure = {_rel(p) for p in closure(SRC / "config" / "schema.py")}
    assert all(
        exempt(ROOT / p)
        or p in ("surfgrasp/config/schema.py",)
        or p.startswith("surfgrasp/io")
        or p == "surfgrasp/artifacts.py"
        for p in schema_closure
    ), sorted(schema_closure)


def _leaves(node, prefix=""):
    if isinstance(node, dict):
        out = {}
        for k, v in node.items():
            out.update(_leaves(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: node}


def test_params_yaml_spells_out_every_schema_field(root):
    """No schema default reaches a stage: every field is in params.yaml (tracked by DVC),
    except optional ones whose default None means "not set" (a Table 3 row's own fit)."""
    from surfgrasp.config.compose import load_params

    written = _leaves(OmegaConf.to_container(OmegaConf.load(root / "params.yaml")))
    typed = _leaves(OmegaConf.to_container(OmegaConf.structured(load_params(root / "params.yaml"))))
    filled = {k: v for k, v in typed.items() if k not in written}
    assert all(v is None for v in filled.values()), f"schema defaults not in params.yaml: {filled}"


def _graph() -> dict[Path, set[Path]]:
    files = sorted(SRC.rglob("*.py"))
    return {f: imports_of(f) for f in files}


def _cycles(graph: dict[Path, set[Path]]) -> list[list[Path]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[Path, int] = {}
    low: dict[Path, int] = {}
    stack: list[Path] = []
    on: set[Path] = set()
    out: list[list[Path]] = []
    counter = 0
    for start, successors in graph.items():
        if start in index:
            continue
        work = [(start, iter(sorted(successors)))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on.add(start)
        while work:
            node, it = work[-1]
            nxt = next(it, None)
            if nxt is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == node:
                            break
                    if len(comp) > 1:
                        out.append(comp)
                continue
            if nxt not in graph:
                continue
            if nxt not in index:
                index[nxt] = low[nxt] = counter
                counter += 1
                stack.append(nxt)
                on.add(nxt)
                work.append((nxt, iter(sorted(graph[nxt]))))
            elif nxt in on:
                low[node] = min(low[node], index[nxt])
    return out


def test_cycle_finder_finds_a_known_cycle():
    a, b, c = Path("a"), Path("b"), Path("c")
    assert [sorted(map(str, comp)) for comp in _cycles({a: {b}, b: {c}, c: {a}})] == [["a", "b", "c"]]
    assert _cycles({a: {b}, b: {c}, c: set()}) == []


def test_no_import_cycle_in_the_package():
    cycles = _cycles(_graph())
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(sorted(_rel(p) for p in c)) for c in cycles)


@pytest.mark.parametrize("stage, script, deps", stages(), ids=[s[0] for s in stages()])
def test_stage_deps_name_only_modules_it_imports(stage, script, deps):
    """A surfgrasp/ dep the stage never imports reruns it for nothing."""
    reached = {_rel(p) for p in closure(script)}
    stale = [d for d in deps if d.startswith("surfgrasp") and not any(_covered(r, [d]) for r in reached)]
    assert not stale, f"stage {stage}: dvc.yaml deps it does not import: {stale}"


def test_pipeline_modules_do_not_import_each_other():
    """Stage modules share code through the package (artifacts.py for stage outputs), so
    editing one stage's module reruns that stage only."""
    pipeline = SRC / "pipeline"
    allowed = {pipeline / "__init__.py", pipeline / "session.py"}
    for module in sorted(pipeline.glob("*.py")):
        others = {p for p in imports_of(module) if p.parent == pipeline and p not in allowed}
        assert not others, f"{_rel(module)} imports {sorted(_rel(p) for p in others)}"
