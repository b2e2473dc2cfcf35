#!/usr/bin/env bash
# Copies the URDFs the tests use (models/urdf/) from the Pinocchio ecosystem's robot
# descriptions, the `example-robot-data` package on the Python registry, with their licences:
# the Panda (Apache-2.0, its own LICENSE), the UR5 (BSD, the package's LICENSE; upstream
# ros-industrial/universal_robot) and Solo-12 (BSD-3-Clause, the package's LICENSE; upstream
# open-dynamic-robot-initiative/robot_properties_solo) and the Unitree G1 humanoid, 29 joints
# (BSD-3-Clause per the package's g1_description README, the package's LICENSE; upstream
# unitreerobotics/unitree_ros). A script to run by hand, not a build step.
set -euo pipefail
cd "$(dirname "$0")/.."
version="${1:-6.0.0}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
pip download "example-robot-data==$version" --no-deps -d "$tmp" >/dev/null
wheel="$(ls "$tmp"/example_robot_data-*.whl)"
root="cmeel.prefix/share/example-robot-data/robots"
mkdir -p models/urdf
unzip -p "$wheel" "$root/panda_description/urdf/panda.urdf" > models/urdf/panda.urdf
unzip -p "$wheel" "$root/panda_description/LICENSE" > models/urdf/panda.LICENSE
unzip -p "$wheel" "$root/ur_description/urdf/ur5_robot.urdf" > models/urdf/ur5_robot.urdf
unzip -p "$wheel" "example_robot_data-$version.dist-info/licenses/LICENSE" > models/urdf/ur5_robot.LICENSE
unzip -p "$wheel" "$root/solo_description/robots/solo12.urdf" > models/urdf/solo12.urdf
unzip -p "$wheel" "example_robot_data-$version.dist-info/licenses/LICENSE" > models/urdf/solo12.LICENSE
unzip -p "$wheel" "$root/g1_description/urdf/g1_29dof_rev_1_0.urdf" > models/urdf/g1_29dof.urdf
unzip -p "$wheel" "example_robot_data-$version.dist-info/licenses/LICENSE" > models/urdf/g1_29dof.LICENSE
echo "models/urdf: panda.urdf, ur5_robot.urdf, solo12.urdf, g1_29dof.urdf (example-robot-data $version)"
