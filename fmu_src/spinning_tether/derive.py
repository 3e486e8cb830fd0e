"""Right-hand side of the spinning tether (SpinningTether, README.md "Equations") in sympy,
for its Taylor integrator: generated into

* ``spinning_tether_taylor.h``: the Taylor recurrences (cs_integrator = taylor);
* ``taylor_program.py``: the same program as data (tests, benchmarks).

model.c evaluates the same equations in C (the attitude part shared with
SpinningTetherOrbit, fmu_src/shared/spinning/spinning_attitude.h); a test checks that the
two agree at random points (tests/test_taylor_integrator.py). Run
``python fmu_src/spinning_tether/derive.py`` (``--check``: only verify the committed
files). The orbit frame and the dipole axis are in :func:`spin_frame`, used by
``../spin_plane_averaged/derive.py`` too.
"""

from __future__ import annotations

import argparse
import importlib.util
import pathlib
import sys

import sympy as sp

HERE = pathlib.Path(__file__).resolve().parent


def _load(name: str, path: pathlib.Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module          # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


taylor_gen = _load("taylor_gen", HERE.parent / "common" / "taylor_gen.py")
invariant = taylor_gen.invariant

# rates of the constraint terms and of the reference normal (README.md)
CONSTRAINT_RATE = 1
KREF_RATE = 3


def vec(names: str) -> sp.Matrix:
    return sp.Matrix(sp.symbols(names, real=True))


def dot(a, b):
    return (a.T * b)[0]


# parameters and inputs, by FMU variable name
inc, ecc = sp.symbols("inclination eccentricity", real=True)
tilt, eps_per_ampere, current = sp.symbols("dipole_tilt eps_per_ampere current", real=True)
S_i, C_i, S_nu, C_nu = sp.symbols("S_i C_i S_nu C_nu", real=True)
S_tilt, C_tilt, S_alpha, C_alpha = sp.symbols("S_tilt C_tilt S_alpha C_alpha", real=True)


def spin_frame():
    """Zenith u = i_O, a/r, and the dipole axis u_m, in the S_x, C_x symbols of nu, i, the
    tilt and the dipole's right ascension alpha; the field direction is
    b = u_m - 3 (u_m . u) u (the field is (mu_m/r^3) b)."""
    u = sp.Matrix([C_nu, C_i * S_nu, S_i * S_nu])
    ar = (1 + ecc * C_nu) / (1 - ecc**2)
    um = sp.Matrix([S_tilt * C_alpha, S_tilt * S_alpha, C_tilt])
    return u, ar, um


# states
iB = vec("iB_x iB_y iB_z")
h = vec("h_x h_y h_z")
nu = sp.Symbol("nu", real=True)
kref = vec("kref_x kref_y kref_z")
tau = sp.Symbol("tau", real=True)


def equations(subs=None):
    """(definitions, derivatives, torque_gg, torque_ed): the right-hand side as named
    intermediate quantities (symbols with their expressions, in order) and the derivatives
    of the states and the two torques (dimensionless, per unit tau) in them; subs
    specializes them (e.g. no current: no electrodynamic torque)."""
    subs = subs or {}
    defs = []

    def let(name, expr):
        value = sp.sympify(expr).subs(subs)
        if value.is_Number:             # e.g. no current: the electrodynamic terms vanish
            return value
        sym = sp.Symbol(name, real=True)
        defs.append((sym, value))
        return sym

    def let_vector(name, vector):
        return sp.Matrix([let(f"{name}_{c}", x) for c, x in zip("xyz", vector)])

    # first integrals of the exact flow, |iB|^2 = 1 and h . iB = 0 (their drift is what
    # the constraint terms correct; the torques use n = iB/|iB|: n n^T = iB iB^T/|iB|^2)
    r2 = let("r2", invariant(dot(iB, iB)))
    inv2 = let("inv2", 1 / r2)
    axial = let("axial", invariant(dot(h, iB)))
    u_expr, ar_expr, um = spin_frame()
    u = let_vector("u", u_expr)
    ar = let("ar", ar_expr)
    ar2 = let("ar2", ar**2)
    ar3 = let("ar3", ar2 * ar)
    g = let("g", 3 * ar3 * inv2 * dot(iB, u))         # K (n . u)/|iB|
    torque_gg = let_vector("torque_gg", g * iB.cross(u))
    eps = let("eps", eps_per_ampere * current)
    e = let("e", eps * ar3)
    umu = let("umu", dot(um, u)) if e != 0 else 0
    b = let_vector("b", um - 3 * umu * u) if e != 0 else um
    nb = let("nb", e * inv2 * dot(iB, b))
    torque_ed = let_vector("torque_ed", nb * iB - e * b)
    d_iB = h.cross(iB) + CONSTRAINT_RATE * (1 - r2) * iB
    d_h = torque_gg + torque_ed - CONSTRAINT_RATE * inv2 * axial * iB
    d_nu = ar2 * sp.sqrt(1 - ecc**2)
    s = taylor_gen.frozen_sign(dot(kref, h))
    hn = let("hn", sp.sqrt(dot(h, h)))
    d_kref = KREF_RATE * (s * h - hn * kref)
    out = [list(d_iB) + list(d_h) + [d_nu] + list(d_kref), list(torque_gg), list(torque_ed)]
    return [defs] + [[sp.sympify(x).subs(subs) for x in group] for group in out]


#: Taylor programs specialized by what the parameters and inputs make zero: (name, the FMU
#: variables' values it needs, the substitution); the first that applies is used.
VARIANTS = [("gg", {"current": 0.0}, {current: 0}),
            ("aligned", {"dipole_tilt": 0.0}, {S_tilt: 0, C_tilt: 1}),
            ("general", {}, {})]


STATES = [(iB[0], "iB_x"), (iB[1], "iB_y"), (iB[2], "iB_z"), (h[0], "h_x"), (h[1], "h_y"),
          (h[2], "h_z"), (nu, "nu"), (kref[0], "kref_x"), (kref[1], "kref_y"),
          (kref[2], "kref_z")]


def taylor_program(name, subs):
    dipole_ra0, ratio = sp.symbols("dipole_ra0 earth_rotation_ratio", real=True)
    prog = taylor_gen.TaylorProgram(
        name, tau, STATES,
        {inc: "inclination", ecc: "eccentricity", tilt: "dipole_tilt",
         eps_per_ampere: "eps_per_ampere", current: "current", dipole_ra0: "dipole_ra0",
         ratio: "earth_rotation_ratio"})
    alpha = tau * ratio + dipole_ra0
    for S, C, angle in [(S_i, C_i, inc), (S_nu, C_nu, nu), (S_tilt, C_tilt, tilt),
                        (S_alpha, C_alpha, alpha)]:
        prog.define(S, sp.sin(angle))
        prog.define(C, sp.cos(angle))
    defs, derivatives, _, _ = equations(subs)
    for sym, expr in defs:
        prog.define(sym, expr)
    for (state, _), d in zip(STATES, derivatives):
        prog.derivative(state, d)
    return prog


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="only verify that the committed generated files are up to date")
    args = ap.parse_args(argv)
    taylor_c, taylor_py = taylor_gen.generated_files(
        [(taylor_program(f"spinning_tether_{name}", subs), cond)
         for name, cond, subs in VARIANTS],
        "fmu_src/spinning_tether/derive.py", "SPINNING_TETHER_TAYLOR_H")
    files = {HERE / "spinning_tether_taylor.h": taylor_c, HERE / "taylor_program.py": taylor_py}
    return taylor_gen.write_generated(files, args.check)


if __name__ == "__main__":
    sys.exit(main())
