#!/usr/bin/env python3
"""IPOPT on the problems of optimizer/tests/common/hs_extended.rs, for docs/optimizer.md.

The same transcriptions as the Rust suite (first `eq` rows equalities, the rest >= 0, range
rows as two rows), solved by IPOPT through CasADi (`pip install casadi`) with its defaults.
Prints one line per problem: name, status, iterations, f, and the published f* it is checked
against; exits 1 when IPOPT misses a published optimum that the suite asserts.

    python3 scripts/ipopt_reference.py [NAME ...]
"""
import math
import sys

import casadi as ca

INF = math.inf
P = []
# IPOPT ends at another local minimum from the published start: hs055 at f = 6.6667 (a vertex
# of the feasible segment), hs098 at f = 4.07124 (its feasible set contains hs097's).
LOCAL = {"hs055", "hs098"}


def problem(name, x0, fstar, f, cons=lambda x: [], eq=0, lb=None, ub=None):
    n = len(x0)
    P.append(dict(name=name, x0=x0, fstar=fstar, f=f, cons=cons, eq=eq,
                  lb=lb or [-INF] * n, ub=ub or [INF] * n))


def rosen(x):
    return 100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2


def dot(a, x):
    return sum(ai * xi for ai, xi in zip(a, x))


def monomial(x, e):
    p = 1
    for xi, ei in zip(x, e):
        if ei != 0:
            p = p * xi ** ei
    return p


HS57_A = [8, 8, 10, 10, 10, 10, 12, 12, 12, 12, 14, 14, 14, 16, 16, 16, 18, 18, 20, 20, 20, 22,
          22, 22, 24, 24, 24, 26, 26, 26, 28, 28, 30, 30, 30, 32, 32, 34, 36, 36, 38, 38, 40, 42]
HS57_B = [0.49, 0.49, 0.48, 0.47, 0.48, 0.47, 0.46, 0.46, 0.45, 0.43, 0.45, 0.43, 0.43, 0.44,
          0.43, 0.43, 0.46, 0.45, 0.42, 0.42, 0.43, 0.41, 0.41, 0.40, 0.42, 0.40, 0.40, 0.41,
          0.40, 0.41, 0.41, 0.40, 0.40, 0.40, 0.38, 0.41, 0.40, 0.40, 0.41, 0.38, 0.40, 0.40,
          0.39, 0.39]
CA = [[-16, 2, 0, 1, 0], [0, -2, 0, 4, 2], [-3.5, 0, 2, 0, 0], [0, -2, 0, -4, -1],
      [0, -9, -2, 1, -2.8], [2, 0, -4, 0, 0], [-1, -1, -1, -1, -1], [-1, -2, -3, -2, -1],
      [1, 2, 3, 4, 5], [1, 1, 1, 1, 1]]
CB = [-40, -2, -0.25, -4, -4, -1, -40, -60, 5, 1]
CC = [[30, -20, -10, 32, -10], [-20, 39, -6, -31, 32], [-10, -6, 10, -6, -10],
      [32, -31, -6, 39, -20], [-10, 32, -10, -20, 30]]
CD = [4, 8, 10, 6, 2]
CE = [-15, -27, -36, -18, -12]
EQ_C = [-6.089, -17.164, -34.054, -5.914, -24.721, -14.986, -24.1, -10.708, -26.662, -22.179]


def hs95_rows(x, b):
    return [
        17.1 * x[0] + 38.2 * x[1] + 204.2 * x[2] + 212.3 * x[3] + 623.4 * x[4] + 1495.5 * x[5]
        - 169 * x[0] * x[2] - 3580 * x[2] * x[4] - 3810 * x[3] * x[4] - 18500 * x[3] * x[5]
        - 24300 * x[4] * x[5] - b[0],
        17.9 * x[0] + 36.8 * x[1] + 113.9 * x[2] + 169.7 * x[3] + 337.8 * x[4] + 1385.2 * x[5]
        - 139 * x[0] * x[2] - 2450 * x[3] * x[4] - 16600 * x[3] * x[5] - 17200 * x[4] * x[5]
        - b[1],
        -273 * x[1] - 70 * x[3] - 819 * x[4] + 26000 * x[3] * x[4] - b[2],
        159.9 * x[0] - 311 * x[1] + 587 * x[3] + 391 * x[4] + 2198 * x[5] - 14000 * x[0] * x[5]
        - b[3],
    ]


def hs95_family(name, fstar, b):
    problem(name, [0.0] * 6, fstar, lambda x: dot([4.3, 31.8, 63.3, 15.8, 68.5, 4.7], x),
            lambda x: hs95_rows(x, b), lb=[0.0] * 6,
            ub=[0.31, 0.046, 0.068, 0.042, 0.028, 0.0134])


problem("hs025", [100.0, 12.5, 3.0], 0.0,
        lambda x: sum((-0.01 * i + ca.exp(-ca.exp(ca.log(25 + (-50 * math.log(0.01 * i)) ** (2 / 3)
                                                             - x[1]) * x[2]) / x[0])) ** 2
                      for i in range(1, 100)),
        lb=[0.1, 0, 0], ub=[100, 25.6, 5])


def hs54_f(x):
    z = lambda k, mu, sigma: (x[k] - mu) / sigma
    z1, z2 = z(0, 1e4, 8e3), z(1, 1, 1)
    h = ((z1 ** 2 + 0.4 * z1 * z2 + z2 ** 2) / 0.96 + z(2, 2e6, 7e6) ** 2 + z(3, 10, 50) ** 2
         + z(4, 1e-3, 0.05) ** 2 + z(5, 1e8, 5e8) ** 2)
    return -ca.exp(-0.5 * h)


problem("hs054", [6e3, 1.5, 4e6, 2, 3e-3, 5e7], -math.exp(-27 / 280), hs54_f,
        lambda x: [x[0] + 4000 * x[1] - 17600], eq=1, lb=[0, -10, 0, 0, -1, 0],
        ub=[2e4, 10, 1e7, 20, 1, 2e8])
problem("hs055", [1, 2, 0, 0, 0, 2], 19 / 3,
        lambda x: x[0] + 2 * x[1] + 4 * x[4] + ca.exp(x[0] * x[3]),
        lambda x: [x[0] + 2 * x[1] + 5 * x[4] - 6, x[0] + x[1] + x[2] - 3, x[3] + x[4] + x[5] - 2,
                   x[0] + x[3] - 1, x[1] + x[4] - 2, x[2] + x[5] - 2],
        eq=6, lb=[0] * 6, ub=[1, INF, INF, 1, INF, INF])


def hs59_f(x):
    a, b = x[0], x[1]
    return (-75.196 + 3.8112 * a + 0.0020567 * a ** 3 - 1.0345e-5 * a ** 4 + 6.8306 * b
            - 0.030234 * a * b + 1.28134e-3 * b * a ** 2 + 2.266e-7 * a ** 4 * b - 0.25645 * b ** 2
            + 0.0034604 * b ** 3 - 1.3514e-5 * b ** 4 + 28.106 / (b + 1) + 5.2375e-6 * a ** 2 * b ** 2
            + 6.3e-8 * a ** 3 * b ** 2 - 7e-10 * a ** 3 * b ** 3 - 3.405e-4 * a * b ** 2
            + 1.6638e-6 * a * b ** 3 + 2.8673 * ca.exp(0.0005 * a * b) - 3.5256e-5 * a ** 3 * b
            - 0.12694 * a ** 2)


problem("hs059", [90, 10], -7.802789469, hs59_f,
        lambda x: [x[0] * x[1] - 700, x[1] - x[0] ** 2 / 125, (x[1] - 50) ** 2 - 5 * (x[0] - 55)],
        lb=[0, 0], ub=[75, 65])
hs95_family("hs097", 3.135805836, [32.97, 25.12, -29.08, -78.02])
hs95_family("hs098", 3.135805836, [32.97, 25.12, -124.08, -173.02])
def hs109_rows(x):
    a, b, c = 50.176, math.sin(0.25), math.cos(0.25)
    q = 0.7533e-3 * a
    s, co = ca.sin, ca.cos
    return [
        x[4] * x[5] * s(-x[2] - 0.25) + x[4] * x[6] * s(-x[3] - 0.25) + 2 * b * x[4] ** 2
        - a * x[0] + 400 * a,
        x[4] * x[5] * s(x[2] - 0.25) + x[5] * x[6] * s(x[2] - x[3] - 0.25) + 2 * b * x[5] ** 2
        - a * x[1] + 400 * a,
        x[4] * x[6] * s(x[3] - 0.25) + x[5] * x[6] * s(x[3] - x[2] - 0.25) + 2 * b * x[6] ** 2
        + 881.779 * a,
        a * x[7] + x[4] * x[5] * co(-x[2] - 0.25) + x[4] * x[6] * co(-x[3] - 0.25) - 200 * a
        - 2 * c * x[4] ** 2 + q * x[4] ** 2,
        a * x[8] + x[4] * x[5] * co(x[2] - 0.25) + x[5] * x[6] * co(x[2] - x[3] - 0.25) - 200 * a
        - 2 * c * x[5] ** 2 + q * x[5] ** 2,
        x[4] * x[6] * co(x[3] - 0.25) + x[5] * x[6] * co(x[3] - x[2] - 0.25) - 22.938 * a
        - 2 * c * x[6] ** 2 + q * x[6] ** 2,
        x[3] - x[2] + 0.55, 0.55 - x[3] + x[2],
        2250000 - x[0] ** 2 - x[7] ** 2, 2250000 - x[1] ** 2 - x[8] ** 2,
    ]


problem("hs109", [0.0] * 9, 5362.06928,
        lambda x: 3 * x[0] + 1e-6 * x[0] ** 3 + 2 * x[1] + 0.522074e-6 * x[1] ** 3, hs109_rows,
        eq=6, lb=[0, 0, -0.55, -0.55, 196, 196, 196, -400, -400],
        ub=[INF, INF, 0.55, 0.55, 252, 252, 252, 800, 800])


def hs118_rows(x, demand):
    rows = []
    for j in range(1, 5):
        for l, top in [(0, 13), (1, 14), (2, 13)]:
            r = x[3 * j + l] - x[3 * j + l - 3] + 7
            rows += [r, top - r]
    for k, need in enumerate(demand):
        rows.append(x[3 * k] + x[3 * k + 1] + x[3 * k + 2] - need)
    return rows


def hs118_f(x):
    return sum(2.3 * x[3 * k] + 0.0001 * x[3 * k] ** 2 + 1.7 * x[3 * k + 1]
               + 0.0001 * x[3 * k + 1] ** 2 + 2.2 * x[3 * k + 2] + 0.00015 * x[3 * k + 2] ** 2
               for k in range(5))


problem("hs118", [20, 55, 15, 20, 60, 20, 20, 60, 20, 20, 60, 20, 20, 60, 20], 664.82045,
        hs118_f, lambda x: hs118_rows(x, [60, 50, 70, 85, 100]),
        lb=[8, 43, 3] + [0] * 12, ub=[21, 57, 16] + [90, 120, 60] * 4)


def main():
    only = set(sys.argv[1:])
    missed = []
    for p in P:
        if only and p["name"] not in only:
            continue
        n = len(p["x0"])
        x = ca.SX.sym("x", n)
        xs = [x[i] for i in range(n)]
        g = p["cons"](xs)
        m = len(g)
        nlp = {"x": x, "f": p["f"](xs)}
        if m:
            nlp["g"] = ca.vertcat(*g)
        s = ca.nlpsol("s", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": 0,
                                          "ipopt.sb": "yes"})
        lbg = [0.0] * m
        ubg = [0.0] * p["eq"] + [INF] * (m - p["eq"])
        r = s(x0=p["x0"], lbx=p["lb"], ubx=p["ub"], lbg=lbg, ubg=ubg)
        st = s.stats()
        f = float(r["f"])
        err = abs(f - p["fstar"]) / max(1.0, abs(p["fstar"]))
        print(f"{p['name']:6} {st['return_status']:24} {st['iter_count']:4} it  f = {f:+.10e}"
              f"  f* = {p['fstar']:+.10e}  rel.err {err:.1e}")
        if err > 1e-6 and p["name"] not in LOCAL:
            missed.append(p["name"])
    if missed:
        print("IPOPT misses the published optimum of", ", ".join(missed))
        sys.exit(1)


if __name__ == "__main__":
    main()
