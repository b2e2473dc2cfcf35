#!/usr/bin/env python3
"""Independent derivation of the conformance cases (DESIGN.md §3).

Nothing here shares code or method with the Rust project: the YAML is read by PyYAML, the
kinematics are homogeneous transforms built in sympy, the dynamics come from Lagrange's equations
(M from the link Jacobians, h from the derivative of the Lagrangian), contact forces and impulses
from an explicit KKT solve, all evaluated in 40-digit mpmath arithmetic.

    python3 tests/conformance/derive.py tests/conformance/<case>    # rewrites <case>/cases.json

Needs sympy and PyYAML (pip install sympy pyyaml). The states are fixed per case (seeded).
"""

import json
import random
import sys
from pathlib import Path

import mpmath as mp
import sympy as sp
import yaml

mp.mp.dps = 40


def rot_z(a):
    return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


def rot_axis(axis, a):
    x, y, z = axis
    c, s = sp.cos(a), sp.sin(a)
    k = sp.Matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    u = sp.Matrix([x, y, z])
    return c * sp.eye(3) + s * k + (1 - c) * u * u.T


def rpy(r, p, y):
    rx = sp.Matrix([[1, 0, 0], [0, sp.cos(r), -sp.sin(r)], [0, sp.sin(r), sp.cos(r)]])
    ry = sp.Matrix([[sp.cos(p), 0, sp.sin(p)], [0, 1, 0], [-sp.sin(p), 0, sp.cos(p)]])
    return rot_z(y) * ry * rx


def num(x):
    # 40-digit floats: exact enough, and they fold (sin(0.1) becomes a number, not a symbol)
    return sp.Float(repr(x), 40) if isinstance(x, float) else sp.Integer(x)


def vec(v, planar):
    v = [num(x) for x in v]
    return sp.Matrix(v + [0] if planar else v)


def unit(v):
    n = sp.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def inertia_of(link, planar):
    """(mass, com, inertia about com) in the link frame, from the documented format."""
    m = num(link["mass"])
    if "shape" in link:
        sh = link["shape"]
        along = unit(list(vec(sh["along"], planar))) if "along" in sh else [0, 0, 0]
        u = sp.Matrix(along)
        if "ellipsoid" in sh:
            L, r = num(sh["ellipsoid"]["length"]), num(sh["ellipsoid"]["radius"])
            a = L / 2
            ax, tr = m * 2 * r**2 / 5, m * (a**2 + r**2) / 5
        elif "cylinder" in sh:
            L, r = num(sh["cylinder"]["length"]), num(sh["cylinder"]["radius"])
            ax, tr = m * r**2 / 2, m * (3 * r**2 + L**2) / 12
        elif "rod" in sh:
            L = num(sh["rod"]["length"])
            ax, tr = 0, m * L**2 / 12
        elif "box" in sh:
            s = list(vec(sh["box"]["size"], planar))
            ext = sum(s[k] * abs(along[k]) for k in range(3))
            I = sp.diag(m * (s[1] ** 2 + s[2] ** 2) / 12, m * (s[0] ** 2 + s[2] ** 2) / 12, m * (s[0] ** 2 + s[1] ** 2) / 12)
            return m, u * ext / 2, I
        else:  # point
            return m, sp.zeros(3, 1), sp.zeros(3, 3)
        I = tr * (sp.eye(3) - u * u.T) + ax * u * u.T
        return m, u * L / 2, I
    com = vec(link.get("com", [0, 0] if planar else [0, 0, 0]), planar)
    iner = link.get("inertia", 0)
    if planar:
        I = sp.diag(0, 0, num(iner))
    else:
        ixx, iyy, izz, ixy, ixz, iyz = [num(x) for x in (iner or [0] * 6)]
        I = sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    return m, com, I


def derive(case_dir):
    model = yaml.safe_load((case_dir / "model.yaml").read_text())
    planar = model.get("planar", False)
    links = model["links"]
    by_name = {l["name"]: l for l in links}
    moving = [l for l in links if l["joint"]["type"] != "fixed"]
    n = len(moving)
    q = sp.symbols(f"q0:{n}")
    qd = sp.symbols(f"qd0:{n}")
    dof = {l["name"]: i for i, l in enumerate(moving)}
    g = vec(model["gravity"], planar)

    pose = {}

    def world(name):
        """(R, p) of the link frame in the world."""
        if name in pose:
            return pose[name]
        l = by_name[name]
        j = l["joint"]
        if planar:
            o = vec(j.get("origin", [0, 0]), True)
            Ro = rot_z(num(j.get("angle", 0)))
        else:
            og = j.get("origin", {}) or {}
            o = vec(og.get("xyz", [0, 0, 0]), False)
            Ro = rpy(*[num(x) for x in og.get("rpy", [0, 0, 0])])
        if j["type"] == "fixed":
            Rj, pj = sp.eye(3), sp.zeros(3, 1)
        else:
            qi = q[dof[name]]
            if j["type"] == "revolute":
                axis = [0, 0, 1] if planar else unit([num(x) for x in j["axis"]])
                Rj, pj = rot_axis(axis, qi), sp.zeros(3, 1)
            else:
                axis = sp.Matrix(unit(list(vec(j["axis"], planar))))
                Rj, pj = sp.eye(3), axis * qi
        if l["parent"] == "world":
            Rp, pp = sp.eye(3), sp.zeros(3, 1)
        else:
            Rp, pp = world(l["parent"])
        R = Rp * Ro * Rj
        p = pp + Rp * (o + Ro * pj)
        pose[name] = (R, p)
        return pose[name]

    qv = sp.Matrix(q)
    qdv = sp.Matrix(qd)
    M = sp.zeros(n, n)
    T = 0
    V = 0
    for l in links:
        m, com, Ic = inertia_of(l, planar)
        if m == 0:
            continue
        R, p = world(l["name"])
        c = p + R * com
        Jv = c.jacobian(qv)
        # angular velocity: ω× = Ṙ Rᵀ
        Rdot = sp.zeros(3, 3)
        for k in range(n):
            Rdot += sp.diff(R, q[k]) * qd[k]
        W = Rdot * R.T
        w = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
        Jw = w.jacobian(qdv)
        Iw = R * Ic * R.T
        M += m * Jv.T * Jv + Jw.T * Iw * Jw
        V += -m * (g.T * c)[0]
    M = M.applyfunc(sp.simplify) if n <= 3 else M
    T = (qdv.T * M * qdv)[0] / 2
    # Lagrange: M q̈ + h = τ with h = (∂(M q̇)/∂q) q̇ − ∂T/∂q + ∂V/∂q
    Mqd = M * qdv
    h = Mqd.jacobian(qv) * qdv - sp.Matrix([sp.diff(T, qk) for qk in q]) + sp.Matrix([sp.diff(V, qk) for qk in q])
    contacts = model.get("contacts", [])
    dim = 2 if planar else 3
    cpos, cjac, cdrift = {}, {}, {}
    for c in contacts:
        R, p = world(c["link"])
        x = (p + R * vec(c["point"], planar))[:dim, :]
        J = x.jacobian(qv)
        drift = (J * qdv).jacobian(qv) * qdv
        cpos[c["name"]], cjac[c["name"]], cdrift[c["name"]] = x, J, drift
    # ∂M/∂q_k and ∂h/∂q, ∂h/∂q̇ for the q̈ Jacobian
    dM = [sp.diff(M, qk) for qk in q]
    dh_dq = h.jacobian(qv)
    dh_dqd = h.jacobian(qdv)

    syms = list(q) + list(qd)
    lam = lambda e: sp.lambdify(syms, e, modules="mpmath")
    fM, fh, fT, fV = lam(M), lam(h), lam(T), lam(V)
    fdM = [lam(d) for d in dM]
    fdhq, fdhqd = lam(dh_dq), lam(dh_dqd)
    fc = {k: (lam(cpos[k]), lam(cjac[k]), lam(cdrift[k])) for k in cpos}

    spec = json.loads((case_dir / "states.json").read_text())
    rng = random.Random(spec.get("seed", 1))
    out = []
    for st in spec["states"]:
        qs = st.get("q") or [round(rng.uniform(-1.2, 1.2), 6) for _ in range(n)]
        qds = st.get("qd") or [round(rng.uniform(-2, 2), 6) for _ in range(n)]
        taus = st.get("tau") or [round(rng.uniform(-10, 10), 6) for _ in range(n)]
        args = [mp.mpf(x) for x in qs + qds]
        Mn = mp.matrix(fM(*args))
        hn = mp.matrix(fh(*args))
        tau = mp.matrix(taus)
        qdd = mp.lu_solve(Mn, tau - hn)
        tolist = lambda v: [float(v[i]) for i in range(v.rows)]
        tomat = lambda A: [[float(A[i, j]) for j in range(A.cols)] for i in range(A.rows)]
        exp = {
            "mass_matrix": tomat(Mn),
            "bias": tolist(hn),
            "qdd": tolist(qdd),
            "kinetic_energy": float(fT(*args)),
            "potential_energy": float(fV(*args)),
        }
        # q̈ Jacobians: ∂q̈/∂q_k = −M⁻¹ (∂M/∂q_k q̈ + ∂h/∂q_k), ∂q̈/∂q̇ = −M⁻¹ ∂h/∂q̇, ∂q̈/∂τ = M⁻¹
        Minv = Mn ** -1
        dhq = mp.matrix(fdhq(*args))
        dq = mp.matrix(n, n)
        for k in range(n):
            col = -(Minv * (mp.matrix(fdM[k](*args)) * qdd + dhq[:, k]))
            for i in range(n):
                dq[i, k] = col[i]
        exp["qdd_jacobian"] = {"q": tomat(dq), "qd": tomat(-(Minv * mp.matrix(fdhqd(*args)))), "tau": tomat(Minv)}
        if contacts:
            exp["contacts"] = {}
            for k, (fp, fj, fd) in fc.items():
                exp["contacts"][k] = {"position": tolist(mp.matrix(fp(*args))), "jacobian": tomat(mp.matrix(fj(*args))), "drift": tolist(mp.matrix(fd(*args)))}
            active = st.get("active", [c["name"] for c in contacts])
            J = mp.matrix(len(active) * dim, n)
            drift = mp.matrix(len(active) * dim, 1)
            for a, name in enumerate(active):
                Ja = mp.matrix(fc[name][1](*args))
                da = mp.matrix(fc[name][2](*args))
                for r in range(dim):
                    drift[a * dim + r] = da[r]
                    for col in range(n):
                        J[a * dim + r, col] = Ja[r, col]
            m = len(active) * dim
            K = mp.matrix(n + m, n + m)
            for i in range(n):
                for j in range(n):
                    K[i, j] = Mn[i, j]
            for r in range(m):
                for col in range(n):
                    K[n + r, col] = J[r, col]
                    K[col, n + r] = -J[r, col]
            rhs = mp.matrix(n + m, 1)
            for i in range(n):
                rhs[i] = tau[i] - hn[i]
            for r in range(m):
                rhs[n + r] = -drift[r]
            sol = mp.lu_solve(K, rhs)
            split = lambda s: [[float(s[n + a * dim + r]) for r in range(dim)] for a in range(len(active))]
            exp["constrained"] = {"active": active, "qdd": [float(sol[i]) for i in range(n)], "forces": split(sol)}
            qdm = mp.matrix(qds)
            rhs = mp.matrix(n + m, 1)
            Mq = Mn * qdm
            for i in range(n):
                rhs[i] = Mq[i]
            sol = mp.lu_solve(K, rhs)
            exp["impact"] = {"active": active, "qd_plus": [float(sol[i]) for i in range(n)], "impulse": split(sol)}
        out.append({"q": qs, "qd": qds, "tau": taus, "expect": exp})
    (case_dir / "cases.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"{case_dir}: {len(out)} cases")


if __name__ == "__main__":
    for d in sys.argv[1:]:
        derive(Path(d))
