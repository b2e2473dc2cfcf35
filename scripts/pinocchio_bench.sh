#!/usr/bin/env bash
# The side-by-side baseline of docs/benchmarks.md: Pinocchio (the Python registry's wheel, with
# its C++ headers and libraries) timing the Panda, Solo-12 and the G1 of models/urdf/ in C++, -O3, on
# one core. The Panda's finger joints are made fixed in a copy of its URDF (as the converter's
# --weld). Compare with `cargo bench --features bench-models --bench urdf_robots`.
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
# Pinocchio's joint variant has 25 types: boost::mpl's default list limit (20) must be raised.
g++ -O3 -DNDEBUG -std=c++17 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  scripts/pinocchio_bench.cpp -I"$prefix/include" -I"$prefix/include/eigen3" \
  -I"$prefix/include/urdfdom" -I"$prefix/include/urdfdom_headers" -L"$prefix/lib" \
  -lpinocchio_parsers -lpinocchio_default -lurdfdom_model -Wl,-rpath,"$prefix/lib" -o "$tmp/bench"
taskset -c 1 "$tmp/bench" models/urdf "$tmp/panda_fixed_fingers.urdf"
