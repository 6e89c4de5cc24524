#!/usr/bin/env bash
# elbow's derivatives and plans against Pinocchio, crocoddyl and Drake, in one run on one
# machine (docs/performance.md quotes it). Run by hand (not by CI), from anywhere:
#   apt-get install libeigen3-dev liburdfdom-headers-dev g++
#   bash benches/peers/run_optim.sh [--skip-drake]
# It makes the peers' own environment (.venv-peers at the repository root, from
# requirements-peers.txt, with the `elbow` package built into it), then:
#   1. validation/peers_derivatives.py: ∂q̈/∂q, ∂q̈/∂q̇, M⁻¹ against Pinocchio's
#      computeABADerivatives on four arms (exits non-zero above 1e-12);
#   2. per call: `elbow bench`'s dynamics_derivatives against a C++ program timing
#      Pinocchio's computeABADerivatives (built against the pip wheel's headers and library),
#      on the same exported URDF (Spong's acrobot), each over 4096 random states;
#   3. validation/peers_plan.py: one swing-up by `elbow plan`, crocoddyl (box-FDDP and box-DDP,
#      crocoddyl_plan.cpp against the wheel's library) and Drake's DirectCollocation (SNOPT,
#      IPOPT): costs by one common evaluator and solve times. Options after the script's name go
#      to peers_plan.py: --skip-drake (Drake's solves take minutes), --drake-time-limit S,
#      --drake-solvers snopt:line,snopt:elbow,ipopt:line, --repeats N.
# ELBOW_PEERS_KEEP_PACKAGE=1 reuses an `elbow` package already in the venv (no rebuild).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
venv="${ELBOW_PEERS_VENV:-$root/.venv-peers}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cargo build --release -q -p elbow-cli --manifest-path "$root/Cargo.toml"
elbow="$root/target/release/elbow"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install -q --disable-pip-version-check -r "$root/requirements-peers.txt"
# ELBOW_PEERS_KEEP_PACKAGE=1 keeps an `elbow` package already built into the venv (saves a build).
if [ "${ELBOW_PEERS_KEEP_PACKAGE:-0}" != 1 ] || ! "$venv/bin/python" -c "import elbow" 2> /dev/null; then
  PATH="$venv/bin:$PATH" "$venv/bin/python" -m pip install -q --disable-pip-version-check \
    --no-build-isolation "$root/crates/elbow-py"
fi
py="$venv/bin/python"

cd "$root"
echo "== 1. values: elbow's derivatives vs Pinocchio's computeABADerivatives"
"$py" validation/peers_derivatives.py --elbow "$elbow"

echo "== 2. per call (ns), Spong's acrobot"
site=$("$py" -c 'import site; print(site.getsitepackages()[0])')
cmeel="$site/cmeel.prefix"
# The definitions the wheel was built with (as run.sh); no -march=native.
g++ -O3 -std=c++17 -DNDEBUG -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION \
  "$here/pinocchio_derivatives.cpp" -o "$work/pin_deriv" \
  -I"$cmeel/include" -I/usr/include/eigen3 -I/usr/include/urdfdom_headers -L"$cmeel/lib" -Wl,-rpath,"$cmeel/lib" \
  -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lboost_filesystem -w
"$elbow" export urdf --arm spong --out "$work/arm.urdf" > /dev/null
g=$("$elbow" info --arm spong --json | "$py" -c 'import json, sys; print(json.load(sys.stdin)["gravity"])')
# Interleaved, three times each: the median of the three medians.
for i in 1 2 3; do
  "$elbow" bench --json --arm spong > "$work/elbow$i.json"
  "$work/pin_deriv" "$work/arm.urdf" "$g" > "$work/pin$i.json"
done
"$py" - "$work" <<'PY'
import json, pathlib, platform, statistics, sys
w = pathlib.Path(sys.argv[1])
e = [{r["op"]: r["ns_per_call"] for r in json.loads((w / f"elbow{i}.json").read_text())["results"]} for i in (1, 2, 3)]
p = [json.loads((w / f"pin{i}.json").read_text()) for i in (1, 2, 3)]
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
print(f"machine: {cpu}, {platform.system()} {platform.release()}")
print(f"{'operation':<24}{'elbow':>9}{'Pinocchio':>11}{'Pin/elbow':>11}  (ns per call, median of 3 runs)")
for op in ["forward_dynamics", "dynamics_derivatives"]:
    a = statistics.median(x[op] for x in e)
    b = statistics.median(x[op] for x in p)
    print(f"{op:<24}{a:>9.1f}{b:>11.1f}{b / a:>10.1f}x")
a = statistics.median(x["step_derivatives_rk4"] for x in e)
print(f"{'step_derivatives_rk4':<24}{a:>9.1f}{'-':>11}{'-':>11}")
PY

echo "== 3. one swing-up: elbow plan vs crocoddyl vs Drake DirectCollocation"
# crocoddyl's headers want Pinocchio's v2 compatibility (as its CMake target says); RPATH (not
# RUNPATH) so that the wheel's libraries find each other.
g++ -O3 -std=c++17 -DNDEBUG -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION \
  -DPINOCCHIO_ENABLE_COMPATIBILITY_WITH_VERSION_2 "$here/crocoddyl_plan.cpp" -o "$work/crocoddyl_plan" \
  -I"$cmeel/include" -I"$cmeel/include/pinocchio/deprecated" -I/usr/include/eigen3 -I/usr/include/urdfdom_headers \
  -L"$cmeel/lib" -Wl,--disable-new-dtags,-rpath,"$cmeel/lib" \
  -lcrocoddyl -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lboost_filesystem -w
"$py" validation/peers_plan.py --elbow "$elbow" --crocoddyl "$work/crocoddyl_plan" "$@"
