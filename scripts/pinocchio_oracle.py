#!/usr/bin/env python3
"""Expected values for the URDF robots of models/urdf/ from Pinocchio (an independent
implementation reading the same files): M(q) (CRBA), the bias h(q, q̇) (RNEA with q̈ = 0) and
q̈ (ABA) at fixed pseudo-random states, written to tests/urdf_oracle/<robot>.json for
dynamics-codegen/tests/urdf.rs, which runs without Pinocchio. A floating base is not
Pinocchio's free-flyer (a quaternion, body-frame velocities) but the converter's six joints:
Pinocchio's root joint is then the composite of prismatic x, y, z and revolute z, y, x, the same
coordinates (x, y, z, yaw, pitch, roll). Usage: pip install pin; python3 scripts/pinocchio_oracle.py
"""
import json
import math
import os
import sys

import numpy as np
import pinocchio as pin

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
ROBOTS = {
    # robot: (file, joints locked at zero, as the converter's `weld`; floating base)
    "panda": ("panda.urdf", ["panda_finger_joint1", "panda_finger_joint2"], False),
    "ur5_robot": ("ur5_robot.urdf", [], False),
    "solo12": ("solo12.urdf", [], True),
    "g1_29dof": ("g1_29dof.urdf", [], True),
}
# The converter's virtual joints (dynamics_codegen::urdf::FLOATING_JOINTS), in q order.
FLOATING = ["floating_x", "floating_y", "floating_z", "floating_yaw", "floating_pitch", "floating_roll"]


def floating_root():
    root = pin.JointModelComposite()
    for j in [pin.JointModelPX(), pin.JointModelPY(), pin.JointModelPZ(),
              pin.JointModelRZ(), pin.JointModelRY(), pin.JointModelRX()]:
        root.addJoint(j)
    return root


def states(n, count, seed):
    """Deterministic states (no numpy RNG, so that the file does not depend on its version)."""
    out = []
    s = seed
    for _ in range(count):
        row = []
        for _ in range(3 * n):
            s = (s * 6364136223846793005 + 1442695040888963407) % (1 << 64)
            row.append(((s >> 11) / float(1 << 53)) * 2.0 - 1.0)
        q, v, tau = row[:n], row[n : 2 * n], row[2 * n :]
        out.append(([1.2 * x for x in q], [0.8 * x for x in v], [3.0 * x for x in tau]))
    return out


def main():
    os.makedirs(os.path.join(ROOT, "tests", "urdf_oracle"), exist_ok=True)
    for name, (file, locked, floating) in ROBOTS.items():
        urdf = os.path.join(ROOT, "models", "urdf", file)
        full = pin.buildModelFromUrdf(urdf, floating_root()) if floating else pin.buildModelFromUrdf(urdf)
        ids = [full.getJointId(j) for j in locked]
        model = pin.buildReducedModel(full, ids, pin.neutral(full)) if ids else full
        data = model.createData()
        names = [model.names[i] for i in range(1, model.njoints)]
        if floating:
            assert names[0] == "root_joint"
            names = FLOATING + names[1:]
        cases = []
        for q, v, tau in states(model.nv, 8, 12345):
            q, v, tau = np.array(q), np.array(v), np.array(tau)
            m = pin.crba(model, data, q)
            m = np.triu(m) + np.triu(m, 1).T
            h = pin.rnea(model, data, q, v, np.zeros(model.nv))
            qdd = pin.aba(model, data, q, v, tau)
            cases.append(
                {
                    "q": q.tolist(),
                    "qd": v.tolist(),
                    "tau": tau.tolist(),
                    "mass_matrix": m.tolist(),
                    "bias": h.tolist(),
                    "qdd": qdd.tolist(),
                }
            )
        out = {
            "robot": name,
            "urdf": f"models/urdf/{file}",
            "welded": locked,
            "floating": floating,
            "oracle": f"pinocchio {pin.__version__}",
            "joints": names,
            "cases": cases,
        }
        path = os.path.join(ROOT, "tests", "urdf_oracle", f"{name}.json")
        with open(path, "w") as f:
            json.dump(out, f, indent=1)
        print(f"{path}: {len(cases)} states, {model.nv} joints")


if __name__ == "__main__":
    sys.exit(main())
