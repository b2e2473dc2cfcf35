#!/usr/bin/env bash
# The side-by-side baseline of docs/benchmarks.md: Pinocchio (the Python registry's wheel, with
# its C++ headers and libraries) timing the Panda, Solo-12 and the G1 of models/urdf/ and the
# five-link biped and the 5/10/20-link chains (exported to URDF from the same YAML by
# `dynamics-codegen export-urdf`) in C++, -O3 (no -march=native: Eigen's alignment must match the
# wheel's prebuilt library, or it crashes), on one core; then the generated
# code's criterion benchmarks on the same core, in ROUNDS (default 2) alternations, and each
# round's ratios with the lowest of them.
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
# Rounds of A then B on the same core (the machine is shared: its speed drifts by 20 % and
# more between minutes), each round's ratio from that round's pair, and the lowest of them.
rounds="${ROUNDS:-2}"
cargo bench -q --no-run --bench dynamics >/dev/null 2>&1
cargo bench -q --no-run --features bench-models --bench chains >/dev/null 2>&1
for r in $(seq "$rounds"); do
  taskset -c 1 "$tmp/bench" models/urdf "$tmp/panda_fixed_fingers.urdf" "$tmp/biped.urdf" "${chains[@]}" \
    | tee "$tmp/pinocchio_$r.txt"
  # The generated code, same core, right after.
  taskset -c 1 cargo bench -q --bench dynamics -- --noplot 'five_link_biped/.*/generated' > "$tmp/ours_$r.txt" 2>&1
  taskset -c 1 cargo bench -q --features bench-models --bench chains -- --noplot 'aba_derivatives_chain/aba' >> "$tmp/ours_$r.txt" 2>&1
done
python3 - "$tmp" "$rounds" <<'PY'
import re, sys
tmp, rounds = sys.argv[1], int(sys.argv[2])
unit = {"ps": 1e-3, "ns": 1.0, "µs": 1e3, "us": 1e3, "ms": 1e6}
pins, ourss = [], []
for r in range(1, rounds + 1):
    pin = {}
    for line in open(f"{tmp}/pinocchio_{r}.txt"):
        robot, what, ns = line.split()
        pin[(robot, what)] = float(ns)
    ours = {}
    for name, v, u in re.findall(r"^(\S+)\s*\n?\s*time:\s+\[\S+ \S+ (\S+) (\S+)", open(f"{tmp}/ours_{r}.txt").read(), re.M):
        ours[name] = float(v) * unit[u]
    pins.append(pin)
    ourss.append(ours)
rows = [("biped", w, f"five_link_biped/{g}/generated") for w, g in [
    ("aba", "aba"), ("crba", "mass_matrix"), ("nle", "bias"), ("aba_derivatives", "aba_derivatives"),
    ("contact_dynamics", "constrained_dynamics"), ("impulse", "impulse")]]
for n in (5, 10, 20):
    rows += [(f"chain_{n}", "aba", f"aba_derivatives_chain/aba/{n}"),
             (f"chain_{n}", "aba_derivatives", f"aba_derivatives_chain/aba_derivatives/{n}")]
print(f"{'model':10} {'quantity':18} {'Pinocchio / generated (ns), each round':>44} {'lowest ratio':>13}")
for robot, what, key in rows:
    pairs = [(p.get((robot, what)), o.get(key)) for p, o in zip(pins, ourss)]
    if any(p is None or o is None for p, o in pairs):
        print(f"{robot:10} {what:18} missing")
        continue
    cells = "  ".join(f"{p:.0f}/{o:.1f} = {p / o:.1f}x" for p, o in pairs)
    print(f"{robot:10} {what:18} {cells:>44} {min(p / o for p, o in pairs):12.1f}x")
PY
