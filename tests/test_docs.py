"""docs/architecture.md's stage diagrams match dvc.yaml (tools/stage_diagram.py)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOOL = ROOT / "tools" / "stage_diagram.py"


def run_tool(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True, check=False)


def test_architecture_diagram_matches_dvc_yaml():
    r = run_tool("--check", str(ROOT / "docs" / "architecture.md"))
    assert r.returncode == 0, r.stderr


def test_every_stage_and_output_is_drawn():
    import yaml

    out = run_tool().stdout
    spec = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    for name, st in spec.items():
        label = f'"{name}@{{surface}}"' if "foreach" in st else f'"{name}"'
        assert label in out, name
        outs = (st.get("do", st)).get("outs", [])
        for o in outs:
            path = (o if isinstance(o, str) else next(iter(o))).replace("${item}", "{surface}")
            if not path.startswith("artifacts/traces/"):
                assert f'[("{path}")]' in out, path


def test_stale_page_is_reported(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# x\n<!-- stage-diagram:begin -->\nold\n<!-- stage-diagram:end -->\ntail\n")
    r = run_tool("--check", str(page))
    assert r.returncode == 1 and "stale" in r.stderr
    assert run_tool("--write", str(page)).returncode == 0
    text = page.read_text()
    assert text.startswith("# x\n") and text.endswith("tail\n") and "flowchart LR" in text
    assert run_tool("--check", str(page)).returncode == 0


def test_readme_is_short_and_every_relative_link_resolves():
    """The README is a front page (at most 200 lines: what it is, the two commands, the
    stages, the headline results and links); every relative link of it and of docs/ names a
    file that exists."""
    import re

    readme = ROOT / "README.md"
    assert len(readme.read_text().splitlines()) <= 200
    pages = [readme, ROOT / "CONTRIBUTING.md", *sorted((ROOT / "docs").glob("*.md"))]
    missing = []
    for page in pages:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" in target or target.startswith("mailto:"):
                continue
            if not (page.parent / target).exists():
                missing.append(f"{page.relative_to(ROOT)}: {target}")
    assert not missing, missing
