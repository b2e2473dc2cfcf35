#!/usr/bin/env bash
# The side-by-side baseline of docs/benchmarks.md: Pinocchio (the Python registry's wheel, with
# its C++ headers and libraries) timing the Panda, Solo-12 and the G1 of models/urdf/ and the
# five-link biped and the 5/10/20-link chains (exported to URDF from the same YAML by
# `dynamics-codegen export-urdf`) in C++, -O3 (no -march=native: Eigen's alignment must match the
# wheel's prebuilt library, or it crashes), on one core; then the generated
# code's criterion benchmarks on the same core, and the ratios of the two runs.
# The Panda's finger joints are made fixed in a copy of its URDF (as the converter's --weld).
# Compare the URDF robots with `cargo bench --features bench-models --bench urdf_robots`.
set -euo pipefail
cd "$(dirname "$0")/.."
pip install --quiet pin cmeel-eigen cmeel-urdfdom-headers
prefix="$(python3 -c 'import cmeel, os; print(os.path.join(os.path.dirname(os.path.dirname(cmeel.__file__)), "cmeel.prefix"))')"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 - "$tmp/panda_fixed_fingers.urdf" <<'PY'
import re, sys
s = open("models/urdf/panda.urdf").read()
for j in ("panda_finger_joint1", "panda_finger_joint2"):
    s = s.replace(f'<joint name="{j}" type="prismatic">', f'<joint name="{j}" type="fixed">')
open(sys.argv[1], "w").write(re.sub(r"<mimic[^>]*/>", "", s))
PY
# Pinocchio's joint variant has 25 types: boost::mpl's default list limit (20) must be raised;
# the visitor of forwardKinematics(q, v, a) needs 7 arguments, above boost::fusion's invoke limit (6).
g++ -O3 -DNDEBUG -Wno-deprecated-declarations -std=c++17 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DBOOST_FUSION_INVOKE_PROCEDURE_MAX_ARITY=12 \
  scripts/pinocchio_bench.cpp -I"$prefix/include" -I"$prefix/include/eigen3" \
  -I"$prefix/include/urdfdom" -I"$prefix/include/urdfdom_headers" -L"$prefix/lib" \
  -lpinocchio_parsers -lpinocchio_default -lurdfdom_model -Wl,-rpath,"$prefix/lib" -o "$tmp/bench"
cargo build --release -q -p dynamics-codegen --bin dynamics-codegen --example chain_yaml
./target/release/dynamics-codegen export-urdf models/five_link_biped.yaml -o "$tmp/biped.urdf"
chains=()
for n in 5 10 20; do
  ./target/release/examples/chain_yaml "$n" > "$tmp/chain_$n.yaml"
  ./target/release/dynamics-codegen export-urdf "$tmp/chain_$n.yaml" -o "$tmp/chain_$n.urdf"
  chains+=("chain_$n=$tmp/chain_$n.urdf")
done
taskset -c 1 "$tmp/bench" models/urdf "$tmp/panda_fixed_fingers.urdf" "$tmp/biped.urdf" "${chains[@]}" \
  | tee "$tmp/pinocchio.txt"
# The generated code, same core, same session.
taskset -c 1 cargo bench -q --bench dynamics -- --noplot 'five_link_biped/.*/generated' > "$tmp/ours.txt" 2>&1
taskset -c 1 cargo bench -q --features bench-models --bench chains -- --noplot 'aba_derivatives_chain/aba' >> "$tmp/ours.txt" 2>&1
python3 - "$tmp/pinocchio.txt" "$tmp/ours.txt" <<'PY'
import re, sys
pin = {}
for line in open(sys.argv[1]):
    robot, what, ns = line.split()
    pin[(robot, what)] = float(ns)
unit = {"ps": 1e-3, "ns": 1.0, "µs": 1e3, "us": 1e3, "ms": 1e6}
ours = {}
for name, v, u in re.findall(r"^(\S+)\s*\n?\s*time:\s+\[\S+ \S+ (\S+) (\S+)", open(sys.argv[2]).read(), re.M):
    ours[name] = float(v) * unit[u]
rows = [("biped", w, f"five_link_biped/{g}/generated") for w, g in [
    ("aba", "aba"), ("crba", "mass_matrix"), ("nle", "bias"), ("aba_derivatives", "aba_derivatives"),
    ("contact_dynamics", "constrained_dynamics"), ("impulse", "impulse")]]
for n in (5, 10, 20):
    rows += [(f"chain_{n}", "aba", f"aba_derivatives_chain/aba/{n}"),
             (f"chain_{n}", "aba_derivatives", f"aba_derivatives_chain/aba_derivatives/{n}")]
print(f"{'model':10} {'quantity':18} {'Pinocchio':>11} {'generated':>11} {'ratio':>7}")
for robot, what, key in rows:
    p, o = pin.get((robot, what)), ours.get(key)
    if p is None or o is None:
        print(f"{robot:10} {what:18} missing ({'Pinocchio' if p is None else 'generated'})")
        continue
    print(f"{robot:10} {what:18} {p:9.1f}ns {o:9.1f}ns {p / o:6.1f}x")
PY
