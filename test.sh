#!/usr/bin/env bash
# The project's one test command (README "Quick start"): the Rust tests, then the Python
# tests (the `elbow` package, the validation scripts, the document's executable claims) in a
# virtual environment that this script makes and fills from pinned lists.
#
# ELBOW_VENV picks the environment's folder (default .venv at the repository root).
set -euo pipefail
cd "$(dirname "$0")"

cargo test --workspace

venv="${ELBOW_VENV:-.venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
py="$venv/bin/python"
"$py" -m pip install -q --disable-pip-version-check -r requirements-test.txt
# The Python package (built by the pinned maturin above, in release mode; maturin's build
# hook runs the `maturin` command, so the environment's bin goes first on PATH).
PATH="$(cd "$(dirname "$py")" && pwd):$PATH" \
  "$py" -m pip install -q --disable-pip-version-check --no-build-isolation ./crates/elbow-py

# Each folder below holds pytest tests; a folder that does not exist yet is skipped.
dirs=()
for d in validation/tests crates/elbow-py/tests; do
  [ -d "$d" ] && dirs+=("$d")
done
if [ ${#dirs[@]} -gt 0 ]; then
  "$py" -m pytest -q "${dirs[@]}"
fi
