#!/usr/bin/env python3
"""Independent derivation of the conformance cases (DESIGN.md §3).

Nothing here shares code or method with the Rust project: the YAML is read by PyYAML, the link
poses are homogeneous transforms built in sympy (then evaluated in 80-digit mpmath arithmetic),
and the dynamics come from Lagrange's equations: M(q) = Σ m Jvᵀ Jv + Jωᵀ I Jω from the link
Jacobians, h from the Christoffel symbols of M and the gradient of V, contact Jacobians and
drifts from the contact points' positions — every derivative by central differences at 80 digits
(nested steps of 1e-25, 1e-15, 1e-8, so each level keeps ≥ 15 correct digits) — and contact forces
and impulses from an explicit KKT solve.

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

mp.mp.dps = 80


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
    # exact rationals: the decimal in the file is the value meant
    return sp.Rational(repr(x)) if isinstance(x, float) else sp.Integer(x)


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


def diff(f, x, k, h):
    """Central difference of f (numbers or mp matrices) along entry k of x."""
    xp, xm = list(x), list(x)
    xp[k] += h
    xm[k] -= h
    return (f(xp) - f(xm)) / (2 * h)


H1, H2, H3 = mp.mpf("1e-25"), mp.mpf("1e-15"), mp.mpf("1e-8")


def derive(case_dir):
    model = yaml.safe_load((case_dir / "model.yaml").read_text())
    planar = model.get("planar", False)
    links = model["links"]
    by_name = {l["name"]: l for l in links}
    moving = [l for l in links if l["joint"]["type"] != "fixed"]
    n = len(moving)
    q = sp.symbols(f"q0:{n}")
    dof = {l["name"]: i for i, l in enumerate(moving)}
    g = mp.matrix([mp.mpf(sp.Rational(repr(float(x)))) for x in model["gravity"]] + ([0] if planar else []))
    pose = {}

    def world(name):
        """(R, p) of the link frame in the world, symbolic in q."""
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

    lam = lambda e: sp.lambdify([q], e, modules="mpmath")
    bodies = []
    for l in links:
        m, com, Ic = inertia_of(l, planar)
        if m == 0:
            continue
        R, p = world(l["name"])
        bodies.append((mp.mpf(m), lam(p + R * com), lam(R), mp.matrix(Ic.tolist())))
    contacts = model.get("contacts", [])
    dim = 2 if planar else 3
    cpoint = {}
    for c in contacts:
        R, p = world(c["link"])
        cpoint[c["name"]] = lam((p + R * vec(c["point"], planar))[:dim, :])

    def mass_matrix(x):
        M = mp.zeros(n, n)
        for m, fc, fR, Ic in bodies:
            Jv = mp.zeros(3, n)
            Jw = mp.zeros(3, n)
            R = mp.matrix(fR(x))
            for k in range(n):
                dc = diff(lambda y: mp.matrix(fc(y)), x, k, H1)
                W = diff(lambda y: mp.matrix(fR(y)), x, k, H1) * R.T  # [ω_k]×
                for r in range(3):
                    Jv[r, k] = dc[r]
                Jw[0, k], Jw[1, k], Jw[2, k] = W[2, 1], W[0, 2], W[1, 0]
            M += m * (Jv.T * Jv) + Jw.T * (R * Ic * R.T) * Jw
        return M

    def potential(x):
        return sum(-m * (g.T * mp.matrix(fc(x)))[0] for m, fc, _, _ in bodies)

    def bias(x, v):
        # h_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) v_j v_k + ∂V/∂q_i
        dM = [diff(mass_matrix, x, k, H2) for k in range(n)]
        h = mp.zeros(n, 1)
        for i in range(n):
            acc = diff(potential, x, i, H2)
            for j in range(n):
                for k in range(n):
                    acc += (dM[k][i, j] - dM[i][j, k] / 2) * v[j] * v[k]
            h[i] = acc
        return h

    def forward(x, v, t):
        return mp.lu_solve(mass_matrix(x), mp.matrix(t) - bias(x, v))

    spec = json.loads((case_dir / "states.json").read_text())
    rng = random.Random(spec.get("seed", 1))
    out = []
    tolist = lambda v: [float(v[i]) for i in range(v.rows)]
    tomat = lambda A: [[float(A[i, j]) for j in range(A.cols)] for i in range(A.rows)]
    for st in spec["states"]:
        qs = st.get("q") or [round(rng.uniform(-1.2, 1.2), 6) for _ in range(n)]
        qds = st.get("qd") or [round(rng.uniform(-2, 2), 6) for _ in range(n)]
        taus = st.get("tau") or [round(rng.uniform(-10, 10), 6) for _ in range(n)]
        x = [mp.mpf(sp.Rational(repr(float(a)))) for a in qs]
        v = [mp.mpf(sp.Rational(repr(float(a)))) for a in qds]
        t = [mp.mpf(sp.Rational(repr(float(a)))) for a in taus]
        Mn = mass_matrix(x)
        hn = bias(x, v)
        tau = mp.matrix(t)
        qdd = mp.lu_solve(Mn, tau - hn)
        vm = mp.matrix(v)
        exp = {
            "mass_matrix": tomat(Mn),
            "bias": tolist(hn),
            "qdd": tolist(qdd),
            "kinetic_energy": float((vm.T * Mn * vm)[0] / 2),
            "potential_energy": float(potential(x)),
        }
        # q̈ Jacobians by differences of the whole forward map
        jq = mp.zeros(n, n)
        jv = mp.zeros(n, n)
        for k in range(n):
            cq = diff(lambda y: forward(y, v, t), x, k, H3)
            cv = diff(lambda y: forward(x, y, t), v, k, H3)
            for i in range(n):
                jq[i, k], jv[i, k] = cq[i], cv[i]
        exp["qdd_jacobian"] = {"q": tomat(jq), "qd": tomat(jv), "tau": tomat(Mn ** -1)}
        if contacts:
            exp["contacts"] = {}
            jac, drift = {}, {}
            for name, fp in cpoint.items():
                P = lambda y: mp.matrix(fp(y))
                J = mp.zeros(dim, n)
                for k in range(n):
                    col = diff(P, x, k, H1)
                    for r in range(dim):
                        J[r, k] = col[r]
                # J̇ q̇ = d²/ds² x(q + s q̇) at s = 0
                s = H1
                xp = [a + s * b for a, b in zip(x, v)]
                xm = [a - s * b for a, b in zip(x, v)]
                d = (P(xp) - 2 * P(x) + P(xm)) / (s * s)
                jac[name], drift[name] = J, d
                exp["contacts"][name] = {"position": tolist(P(x)), "jacobian": tomat(J), "drift": tolist(d)}
            active = st.get("active", [c["name"] for c in contacts])
            m = len(active) * dim

            def kkt(y, w, t, impact):
                """[q̈; f] of the contact algorithm, or [q̇⁺; Λ] of the impact, at (y, w, t) from
                scratch: K = [M −Jᵀ; J 0] (forces act on the robot)."""
                My = mass_matrix(y)
                K = mp.zeros(n + m, n + m)
                for i in range(n):
                    for j in range(n):
                        K[i, j] = My[i, j]
                for a, name in enumerate(active):
                    P = lambda z: mp.matrix(cpoint[name](z))
                    for col in range(n):
                        c = diff(P, y, col, H1)
                        for r in range(dim):
                            K[n + a * dim + r, col] = c[r]
                            K[col, n + a * dim + r] = -c[r]
                rhs = mp.zeros(n + m, 1)
                if impact:
                    Mw = My * mp.matrix(w)
                    for i in range(n):
                        rhs[i] = Mw[i]
                else:
                    hy = bias(y, w)
                    for i in range(n):
                        rhs[i] = t[i] - hy[i]
                    for a, name in enumerate(active):
                        P = lambda z: mp.matrix(cpoint[name](z))
                        yp = [p + H1 * b for p, b in zip(y, w)]
                        ym = [p - H1 * b for p, b in zip(y, w)]
                        d = (P(yp) - 2 * P(y) + P(ym)) / (H1 * H1)
                        for r in range(dim):
                            rhs[n + a * dim + r] = -d[r]
                return mp.lu_solve(K, rhs)

            split = lambda sol: [[float(sol[n + a * dim + r]) for r in range(dim)] for a in range(len(active))]
            sol = kkt(x, v, t, False)
            exp["constrained"] = {"active": active, "qdd": [float(sol[i]) for i in range(n)], "forces": split(sol)}
            sol = kkt(x, v, t, True)
            exp["impact"] = {"active": active, "qd_plus": [float(sol[i]) for i in range(n)], "impulse": split(sol)}

            def jacobian(f, at):
                cols = [diff(f, at, k, H3) for k in range(n)]
                return [[float(cols[k][i]) for k in range(n)] for i in range(n + m)]

            # rows: q̈ then the active contacts' forces (q̇⁺ then the impulses)
            exp["constrained_jacobian"] = {
                "q": jacobian(lambda y: kkt(y, v, t, False), x),
                "qd": jacobian(lambda w: kkt(x, w, t, False), v),
                "tau": jacobian(lambda u: kkt(x, v, u, False), t),
            }
            exp["impact_jacobian"] = {
                "q": jacobian(lambda y: kkt(y, v, t, True), x),
                "qd": jacobian(lambda w: kkt(x, w, t, True), v),
            }
        names = [l["joint"]["name"] for l in moving]
        out.append({"joints": names, "q": qs, "qd": qds, "tau": taus, "expect": exp})
    (case_dir / "cases.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"{case_dir}: {len(out)} cases")


if __name__ == "__main__":
    for d in sys.argv[1:]:
        derive(Path(d))
