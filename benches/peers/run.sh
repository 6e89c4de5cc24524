#!/usr/bin/env bash
# Side-by-side timings: elbow vs Pinocchio vs MuJoCo, on the same arm, in one run on one
# machine. Run by hand (not by CI), from anywhere:
#   pip install pin mujoco && apt-get install libeigen3-dev liburdfdom-headers-dev g++
#   bash benches/peers/run.sh [ARM]      # ARM: a preset or arm file (default: spong)
# It exports the arm with `elbow export urdf|mjcf`, builds two small timing programs against
# the pip wheels' own headers and libraries, and prints one table.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
arm=${1:-spong}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cargo build --release -q -p elbow-cli --manifest-path "$root/Cargo.toml"
elbow="$root/target/release/elbow"
"$elbow" export urdf --arm "$arm" --out "$work/arm.urdf"
"$elbow" export mjcf --arm "$arm" --out "$work/arm.xml"

site=$(python3 -c 'import site; print(site.getsitepackages()[0])')
cmeel="$site/cmeel.prefix"
mj="$site/mujoco"
mjlib=$(ls "$mj"/libmujoco.so.* | head -n 1)
ln -sf "$mjlib" "$work/libmujoco.so"

# The definitions the wheel was built with (from its CMake config); no -march=native, which
# would change Eigen's alignment from the library's and crash.
g++ -O3 -std=c++17 -DNDEBUG -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION \
  "$here/pinocchio_bench.cpp" -o "$work/pin_bench" \
  -I"$cmeel/include" -I/usr/include/eigen3 -I/usr/include/urdfdom_headers -L"$cmeel/lib" -Wl,-rpath,"$cmeel/lib" \
  -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lboost_filesystem -w
gcc -O3 -march=native "$here/mujoco_bench.c" -o "$work/mj_bench" -I"$mj/include" \
  -L"$work" -Wl,-rpath,"$mj" -lmujoco -lm

gcc -O3 -march=native "$here/closed_form.c" -o "$work/c_bench" -lm
params=$("$elbow" info --arm "$arm" --json | python3 -c '
import json, sys
a = json.load(sys.stdin); l1, l2 = a["link1"], a["link2"]
print(l1["mass"], l2["mass"], l1["length"], l2["length"], l1["com"], l2["com"], l1["inertia"], l2["inertia"], a["gravity"], *a["friction"])')

"$elbow" bench --json --arm "$arm" > "$work/elbow.json"
"$work/c_bench" $params > "$work/c.json"
"$work/pin_bench" "$work/arm.urdf" > "$work/pin.json"
"$work/mj_bench" "$work/arm.xml" > "$work/mj.json"

python3 - "$work" <<'PY'
import json, pathlib, platform, sys
w = pathlib.Path(sys.argv[1])
e = {r["op"]: r["ns_per_call"] for r in json.loads((w / "elbow.json").read_text())["results"]}
p = json.loads((w / "pin.json").read_text())
m = json.loads((w / "mj.json").read_text())
c = json.loads((w / "c.json").read_text())
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
print(f"machine: {cpu}, {platform.system()} {platform.release()}")
print(f"{'operation':<26}{'elbow':>8}{'C':>8}{'Pinocchio':>11}{'MuJoCo':>9}{'elbow/C':>9}{'Pin/elbow':>11}{'MJ/elbow':>10}  (ns per call)")
for op in ["fk", "jacobian", "ik", "mass_matrix", "inverse_dynamics", "forward_dynamics", "step_rk4", "step_semi_implicit_euler"]:
    pe, mu, cc = p.get(op), m.get(op), c.get(op)
    f = lambda v: f"{v:.1f}" if v is not None else "-"
    r = lambda v: f"{v / e[op]:.1f}x" if v is not None else "-"
    rc = f"{e[op] / cc:.2f}x" if cc is not None else "-"
    print(f"{op:<26}{e[op]:>8.1f}{f(cc):>8}{f(pe):>11}{f(mu):>9}{rc:>9}{r(pe):>11}{r(mu):>10}")
PY
