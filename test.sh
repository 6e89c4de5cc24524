#!/usr/bin/env bash
# The project's one test command (README "Quick start"): the Rust tests, then the Python
# tests (the `elbow` package, the validation scripts, the document's executable claims) in a
# virtual environment that this script makes and fills from pinned lists.
#
# ELBOW_VENV picks the environment's folder (default .venv at the repository root).
set -euo pipefail
cd "$(dirname "$0")"

# Each stage prints its wall time when it ends (`== stage: NAME (N s)`), and the run its
# total: the README's "How long the tests take" quotes them.
started=$SECONDS
stage() {
  local name="$1" t0=$SECONDS
  shift
  "$@"
  echo "== stage: $name ($((SECONDS - t0)) s)"
}

stage "cargo build (tests)" cargo test --workspace --no-run
stage "cargo test" cargo test --workspace

venv="${ELBOW_VENV:-.venv}"
make_venv() {
  if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
  fi
  "$venv/bin/python" -m pip install -q --disable-pip-version-check -r requirements-test.txt
}
stage "venv + pip install" make_venv
py="$venv/bin/python"
# The Python package (built by the pinned maturin above, in release mode; maturin's build
# hook runs the `maturin` command, so the environment's bin goes first on PATH).
build_python_package() {
  PATH="$(cd "$(dirname "$py")" && pwd):$PATH" \
    "$py" -m pip install -q --disable-pip-version-check --no-build-isolation ./crates/elbow-py
}
stage "python package build" build_python_package
# The release binary the document tests run (their fixture would build it too, unseen).
stage "cargo build --release (elbow)" cargo build --release -q -p elbow-cli

# Each folder below holds pytest tests; a folder that does not exist yet is skipped.
dirs=()
for d in validation/tests crates/elbow-py/tests; do
  [ -d "$d" ] && dirs+=("$d")
done
if [ ${#dirs[@]} -gt 0 ]; then
  stage "pytest" "$py" -m pytest -q "${dirs[@]}"
fi
echo "== all stages: $((SECONDS - started)) s"
