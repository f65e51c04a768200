#!/usr/bin/env python3
"""Side-by-side baseline: the racebike mass matrix M(y) built and CSE'd by
CasADi from the same spec, emitted as C, compiled with gcc -O3 and timed on
the same seeded states as `cargo bench -p runtime --bench equations`.

Not part of CI (it needs `pip install casadi`); run it by hand:

    pip install casadi
    python3 tools/compare/casadi_mass_matrix.py

It reads model-spec/racebike.toml with the same conventions as
runtime::reference (chain composed from the joints, velocities as time
derivatives of positions along ydot, M = sum J_vz^T m J_vz + J_wz^T T J_wz,
Eq. 3.20), so both sides compute the same matrix; the script checks that
against `bike-aim eval` before timing.
"""

import json
import math
import os
import subprocess
import sys
import tempfile
import time
import tomllib

import casadi as ca

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
UNITS = {"kg": 1.0, "m": 1.0, "mm": 1e-3, "cm": 1e-2, "deg": math.pi / 180, "rad": 1.0, "g": 1e-3}


def quantity(text):
    """'0.102 m' -> 0.102; 'kg m^2' style units: only the leading scale matters here."""
    num, _, unit = text.strip().partition(" ")
    scale = 1.0
    for f in unit.replace("*", " ").split():
        sym, _, exp = f.partition("^")
        scale *= UNITS.get(sym, 1.0) ** (int(exp) if exp else 1)
    return float(num) * scale


def load(path):
    spec = tomllib.load(open(path, "rb"))
    params = {k: quantity(v) for k, v in spec["parameters"].items()}
    val = lambda s: 0.0 if s == 0 else params[s]
    return spec, params, val


def rot(axis, angle):
    c, s = ca.cos(angle), ca.sin(angle)
    if axis == [1, 0, 0] or axis == "x":
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))
    if axis == [0, 1, 0] or axis == "y":
        return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def quat(e0, e1, e2, e3):
    return ca.vertcat(
        ca.horzcat(e0**2 + e1**2 - e2**2 - e3**2, 2 * (e1 * e2 - e0 * e3), 2 * (e0 * e2 + e1 * e3)),
        ca.horzcat(2 * (e0 * e3 + e1 * e2), e0**2 - e1**2 + e2**2 - e3**2, 2 * (e2 * e3 - e0 * e1)),
        ca.horzcat(2 * (e1 * e3 - e0 * e2), 2 * (e0 * e1 + e2 * e3), e0**2 - e1**2 - e2**2 + e3**2),
    )


def build(spec, val):
    y = ca.SX.sym("y", 12)
    z = ca.SX.sym("z", 11)
    points = {p["name"]: p for p in spec["point"]}
    bodies = {b["id"]: b for b in spec["body"]}
    frames = {}
    iy = 7
    for j in spec["joint"]:
        if j["type"] == "floating":
            frames[j["child"]] = (quat(y[3], y[4], y[5], y[6]), y[0:3])
            continue
        a_p, r_p = frames[j["parent"]]
        o = ca.DM([val(v) for v in points[j["origin"]]["at"]]) if "origin" in j else ca.DM.zeros(3)
        pre = ca.DM.eye(3)
        for pr in j.get("pre_rotation", []):
            pre = pre @ rot(pr["axis"], val(pr["angle"]))
        q = y[iy]
        iy += 1
        if j["type"] == "revolute":
            frames[j["child"]] = (a_p @ pre @ rot(j["axis"], q), r_p + a_p @ o)
        else:
            ax = ca.DM(j["axis"])
            frames[j["child"]] = (a_p @ pre, r_p + a_p @ (o + pre @ ax * q))
    # ydot(y, z): pdot = 1/2 L^T omega.
    e0, e1, e2, e3 = y[3], y[4], y[5], y[6]
    L = ca.vertcat(ca.horzcat(-e1, e0, e3, -e2), ca.horzcat(-e2, -e3, e0, e1), ca.horzcat(-e3, e2, -e1, e0))
    ydot = ca.vertcat(z[0:3], 0.5 * L.T @ z[3:6], z[6:11])
    M = ca.SX.zeros(11, 11)
    for bid, b in bodies.items():
        a, r = frames[bid]
        cog = r + a @ ca.DM([val(v) for v in b["cog"]])
        v = ca.jtimes(cog, y, ydot)
        adot = ca.reshape(ca.jtimes(ca.reshape(a, 9, 1), y, ydot), 3, 3)
        w_skew = a.T @ adot
        w = ca.vertcat(w_skew[2, 1], w_skew[0, 2], w_skew[1, 0])
        jv = ca.jacobian(v, z)
        jw = ca.jacobian(w, z)
        t = ca.DM([[val(e) for e in row] for row in b["inertia"]])
        M += val(b["mass"]) * (jv.T @ jv) + jw.T @ t @ jw
    return y, M


def states(n):
    """The LCG states of runtime/benches/equations.rs, bit for bit."""
    s = 0x9E3779B97F4A7C15
    out = []
    for _ in range(n):
        vals = []
        for _ in range(23):
            s = (s * 6364136223846793005 + 1442695040888963407) % (1 << 64)
            vals.append(((s >> 11) / float(1 << 53)) * 2.0 - 1.0)
        y, z = vals[:12], vals[12:]
        q = math.sqrt(sum(e * e for e in y[3:7]))
        y[3:7] = [e / q for e in y[3:7]]
        out.append((y, z))
    return out


HARNESS = r"""
#include <stdio.h>
#include <time.h>
#include "m.h"
int main(void) {
  static double ys[64][12] = {YS};
  double out[121]; const double* arg[1]; double* res[1]; casadi_int iw[64]; double w[WSIZE];
  res[0] = out; double sink = 0; struct timespec a, b;
  for (int pass = 0; pass < 2; pass++) {
    long n = 2000000;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long i = 0; i < n; i++) { arg[0] = ys[i & 63]; M(arg, res, iw, w, 0); sink += out[12]; }
    clock_gettime(CLOCK_MONOTONIC, &b);
    if (pass) printf("%.2f ns per call (sink %g)\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / n, sink);
  }
  return 0;
}
"""


def main():
    spec, params, val = load(os.path.join(ROOT, "model-spec", "racebike.toml"))
    t0 = time.perf_counter()
    y, M = build(spec, val)
    f = ca.Function("M", [y], [M], {"cse": True})
    t_build = time.perf_counter() - t0
    print(f"CasADi {ca.__version__}: built and CSE'd M in {t_build * 1e3:.1f} ms, {f.n_instructions()} instructions, {f.n_nodes()} nodes")
    xs = states(64)
    # Same matrix as the generated code (through `bike-aim eval`).
    exe = os.path.join(ROOT, "target", "release", "bike-aim")
    if os.path.exists(exe):
        inp = json.dumps([{"y": xs[0][0], "z": xs[0][1]}])
        ours = json.loads(subprocess.run([exe, "eval"], input=inp, capture_output=True, text=True, check=True).stdout)[0]["M"]
        theirs = f(xs[0][0]).full()
        err = max(abs(ours[i][j] - theirs[i][j]) for i in range(11) for j in range(11))
        print(f"max |M_bike-aim - M_casadi| at state 0: {err:.2e}")
    with tempfile.TemporaryDirectory() as d:
        cg = ca.CodeGenerator("m.c", {"with_header": True})
        cg.add(f)
        cg.generate(d + os.sep)
        ys = ",".join("{" + ",".join(repr(v) for v in s[0]) + "}" for s in xs)
        sz = f.sz_w()
        open(os.path.join(d, "main.c"), "w").write(HARNESS.replace("{YS}", "{" + ys + "}").replace("WSIZE", str(max(sz, 1))))
        subprocess.run(["gcc", "-O3", "-o", "bench", "m.c", "main.c", "-lm"], cwd=d, check=True)
        out = subprocess.run(["./bench"], cwd=d, capture_output=True, text=True, check=True).stdout
        print("CasADi C code, gcc -O3:", out.strip())


if __name__ == "__main__":
    sys.exit(main())
