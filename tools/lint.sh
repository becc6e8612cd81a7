#!/usr/bin/env bash
# Lint, format check and type check (CI runs this before pytest; settings in pyproject.toml).
# Run from anywhere; uses the project's .venv when there is one, else the active Python.
set -euo pipefail
cd "$(dirname "$0")/.."
py=python
[ -x .venv/bin/python ] && py=.venv/bin/python
# Packages whose interfaces other code builds on; mypy checks these (and what they import).
typed=(surfgrasp/geometry surfgrasp/models surfgrasp/transfer surfgrasp/cli)
status=0
"$py" -m ruff check . || status=1
"$py" -m ruff format --check . || status=1
"$py" -m mypy "${typed[@]}" || status=1
exit "$status"
