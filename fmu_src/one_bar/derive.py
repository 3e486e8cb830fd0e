"""Equations of motion of the one-bar (rigid dumbbell) electrodynamic tether, derived from
first principles, checked, and generated into ``one_bar_generated.h`` (C over ``real_t``)
and ``reference_rhs.py`` (numpy, for tests and benchmarks).

Run ``python fmu_src/one_bar/derive.py`` (``--check``: only verify the committed files).

A rigid bar OB (mass m_T, length L, direction u = (c phi c theta, -s phi, c phi s theta))
with an end mass m_B at B. The Lagrangian is the per-unit-mass Lagrangian l of the orbital
frame integrated over the bar and the end mass; because l is quadratic in the distance s
from O, it is (m_B + m_T/3) L^2 omega^2 times a function of the angles only: in units of
(m_B + m_T/3) L^2 omega^2 the equations depend on eps and i alone,
eps = 3 f_e I_m mu_m / ((m_T + 3 m_B) mu).

Checks: the equations equal the literature form (Pelaez et al. 2000, the two-bar paper's
Ref. 8, in our sign convention for phi); the two-bar Lagrangian and generalized forces of
``../two_bar/derive.py`` restricted to a straight tether (theta2 = theta1, phi2 = phi1)
reduce to these equations, with eps = (the two-bar torque) / (the moment of inertia about O).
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
    spec.loader.exec_module(module)
    return module


tb = _load("two_bar_derive", HERE.parent / "two_bar" / "derive.py")   # symbols, printers
taylor_gen = tb.taylor_gen

delta = sp.Symbol("delta", positive=True)      # m_T / m_B (drops out)
eps = sp.Symbol("eps", real=True)
nu, inc = tb.nu, tb.inc
th, ph = tb.th1, tb.ph1                         # one bar: the symbols of bar 1
thd, phd = tb.th1d, tb.ph1d
q = sp.Matrix([th, ph])
qd = sp.Matrix([thd, phd])
s = tb.s
u = tb.bar_direction(th, ph)
inertia = delta / 3 + 1                          # (m_B + m_T/3) / m_B, per m_B L^2


def time_derivative(expr):
    return sum((sp.diff(expr, a) * b for a, b in zip(q, qd)), sp.S.Zero)


def point_lagrangian(r):
    x, y, z = r
    rd = r.applyfunc(time_derivative)
    return rd.dot(rd) / 2 + (x * rd[2] - z * rd[0]) + (3 * x**2 - y**2) / 2


def one_bar_lagrangian():
    """Integral of l over the bar (density delta) and the end mass, per unit inertia."""
    lag = delta * sp.integrate(sp.expand(point_lagrangian(s * u)), (s, 0, 1))
    lag += point_lagrangian(u)
    return sp.expand(sp.simplify(lag / inertia))


def lorentz_generalized_forces():
    """Virtual work of I(s) u x B along the bar: only int s I ds = f_e I_m L^2 works
    (r(0) = O is fixed); f_e I_m mu_m / (mu m_B) / inertia = eps."""
    force_dir = u.cross(tb.b_field)
    Q = sp.zeros(2, 1)
    for j, qj in enumerate(q):
        integrand = sp.Poly(sp.expand(force_dir.dot((s * u).diff(qj))), s)
        assert integrand.coeff_monomial(1) == 0
        Q[j] = integrand.coeff_monomial(s) * eps
    return Q


def equations(lag):
    M = sp.Matrix(2, 2, lambda i, j: sp.diff(lag, qd[i], qd[j]))
    p = sp.Matrix([sp.diff(lag, v) for v in qd])
    f = sp.Matrix([sp.diff(lag, q[i]) - time_derivative(p[i]) for i in range(2)])
    return M, f


def literature_accelerations():
    """Pelaez et al. (2000) one-bar equations, phi positive toward the orbital angular
    momentum (the sign convention of the two-bar paper's generalized forces)."""
    c, sn, tan = sp.cos, sp.sin, sp.tan
    si, ci, snu, cnu = sn(inc), c(inc), sn(nu), c(nu)
    thdd = (2 * (1 + thd) * phd * tan(ph) - 3 * sn(th) * c(th)
            - eps * (ci + tan(ph) * si * (2 * snu * c(th) - cnu * sn(th))))
    phdd = (-sn(ph) * c(ph) * ((1 + thd) ** 2 + 3 * c(th) ** 2)
            + eps * si * (c(th) * cnu + 2 * sn(th) * snu))
    return sp.Matrix([thdd, phdd])


def run_checks(lag, M, f, Q):
    print("checks:")
    acc = M.LUsolve(f + Q)
    lit = literature_accelerations()
    for k, name in enumerate(["theta''", "phi''"]):
        # tan = sin/cos; the numerator over the common denominator (powers of cos phi)
        diff = sp.together(acc[k] - lit[k].subs(sp.tan(ph), sp.sin(ph) / sp.cos(ph)))
        assert tb.trig_canonical(sp.numer(diff)) == 0, name
        print(f"  ok: {name} = the literature (Ref. 8) form")
    assert not (lag.free_symbols & {delta}), "delta does not drop out"
    print("  ok: in units of (m_B + m_T/3) L^2 omega^2 the equations do not depend on delta")

    # rigid limit of the two-bar model: theta2 = theta1, phi2 = phi1
    lag2 = tb.two_bar_lagrangian()
    Q2 = tb.lorentz_generalized_forces()
    rigid = {tb.th2: th, tb.ph2: ph, tb.th2d: thd, tb.ph2d: phd}
    I_O = (tb.d1 * tb.Lam**2 / 3 + tb.d2 * (tb.Lam**2 + tb.Lam * (1 - tb.Lam)
                                            + (1 - tb.Lam) ** 2 / 3) + 1)
    constant = tb.trig_canonical(lag2.subs(rigid) - I_O * lag)
    assert constant.free_symbols <= {tb.Lam, tb.d1, tb.d2}, constant
    print("  ok: two-bar Lagrangian on straight configurations = I_O x one-bar Lagrangian"
          " + constant")
    # the virtual work of a rigid rotation sums the forces on both bars' coordinates
    eps_rigid = (tb.C_ / 3) * (tb.eps1 * tb.Lam**2 + tb.eps2 / tb.fe2 * tb.Lam * (1 - tb.Lam)
                               + tb.eps2 * (1 - tb.Lam) ** 2) / I_O
    for a, b, k in [(0, 2, 0), (1, 3, 1)]:
        combined = (Q2[a] + Q2[b]).subs(rigid)
        assert tb.trig_canonical(combined - I_O * Q[k].subs(eps, eps_rigid)) == 0
    print("  ok: two-bar generalized forces on straight configurations = one-bar forces with"
          " eps = (C/3)(eps1 L^2 + eps2/fe2 L(1-L) + eps2 (1-L)^2) / I_O")
    uniform = {tb.Lam: sp.Rational(1, 2), tb.d1: delta / 2, tb.d2: delta / 2,
               tb.fe2: sp.Rational(1, 2), tb.eps2: tb.eps1}
    assert sp.simplify(eps_rigid.subs(uniform) - tb.eps1) == 0
    print("  ok: for the uniform tether that eps is the two-bar eps")


HEADER_C = """\
/* GENERATED by fmu_src/one_bar/derive.py -- do not edit; regenerate with
 *     python fmu_src/one_bar/derive.py
 * One-bar (rigid dumbbell) electrodynamic tether, in units of (m_B + m_T/3) L^2 omega^2,
 * time nu. S_x = sin x, C_x = cos x. Written over real_t, integer powers as products. */
#ifndef ONE_BAR_GENERATED_H
#define ONE_BAR_GENERATED_H

#include "scalar.h"

/* M q'' = f + Q_ed for q = (theta, phi), eps already modulated. */
static void one_bar_equations(const real_t q[2], const real_t qd[2], real_t S_i, real_t C_i,
                              real_t S_nu, real_t C_nu, real_t eps,
                              real_t M[4], real_t f[2], real_t Q_ed[2])
{
    const real_t theta1 = q[0], phi1 = q[1];
    const real_t theta1_rate = qd[0], phi1_rate = qd[1];
    const real_t S_th1 = sin(theta1), C_th1 = cos(theta1), S_ph1 = sin(phi1),
                 C_ph1 = cos(phi1);
"""

ENERGY_C = """\
/* Jacobi integral (energy in the orbital frame) per unit (m_B + m_T/3) L^2 omega^2. */
static real_t one_bar_jacobi(const real_t q[2], const real_t qd[2])
{
    const real_t theta1 = q[0], phi1 = q[1];
    const real_t theta1_rate = qd[0], phi1_rate = qd[1];
    const real_t S_th1 = sin(theta1), C_th1 = cos(theta1), S_ph1 = sin(phi1),
                 C_ph1 = cos(phi1);
"""

UNUSED_C = ("    (void)theta1; (void)phi1; (void)theta1_rate; (void)phi1_rate;\n"
            "    (void)S_th1; (void)C_th1; (void)S_ph1; (void)C_ph1;\n")

HEADER_PY = '''\
"""GENERATED by fmu_src/one_bar/derive.py -- do not edit; regenerate with
    python fmu_src/one_bar/derive.py

Numpy right-hand side of the one-bar tether equations (the same sympy expressions as
one_bar_generated.h), for tests and benchmarks. Not used by the package itself.
State x = (theta, phi, theta', phi'), time nu.
"""

import numpy as np


def equations(q, qd, S_i, C_i, S_nu, C_nu, eps):
    """M (2x2), f, Q_ed with M q'' = f + Q_ed."""
    theta1, phi1 = q
    theta1_rate, phi1_rate = qd
    S_th1, C_th1, S_ph1, C_ph1 = np.sin(theta1), np.cos(theta1), np.sin(phi1), np.cos(phi1)
    M = np.empty((2, 2))
    f = np.empty(2)
    Q_ed = np.empty(2)
'''

ENERGY_PY = '''

def jacobi(q, qd):
    """Jacobi integral per unit (m_B + m_T/3) L^2 omega^2."""
    theta1, phi1 = q
    theta1_rate, phi1_rate = qd
    S_th1, C_th1, S_ph1, C_ph1 = np.sin(theta1), np.cos(theta1), np.sin(phi1), np.cos(phi1)
'''

RHS_PY = '''

def rhs(nu, x, eps=0.0, inclination=0.0, current_modulation=0.0,
        current_modulation_peak=np.pi / 2):
    """x' at nu (same parameters as the OneBarTether FMU)."""
    x = np.asarray(x, dtype=float)
    modulation = 1.0 + current_modulation * np.cos(2.0 * (nu - current_modulation_peak))
    M, f, Q_ed = equations(x[:2], x[2:], np.sin(inclination), np.cos(inclination),
                           np.sin(nu), np.cos(nu), eps * modulation)
    return np.concatenate([x[2:], np.linalg.solve(M, f + Q_ed)])
'''


def _simplify(expr):
    e = sp.expand(tb.trig_canonical(expr))
    return sp.collect(e, list(qd) + [eps] + list(tb._SIN) + list(tb._COS), func=sp.factor)


def sources(M, f, Q, h):
    exprs = [M[0, 0], M[0, 1], M[1, 1], f[0], f[1], Q[0], Q[1]]
    targets = [("M", 0), ("M", 1), ("M", 3), ("f", 0), ("f", 1), ("Q_ed", 0), ("Q_ed", 1)]
    repl, reduced = sp.cse([_simplify(e) for e in exprs], symbols=sp.numbered_symbols("t"),
                           optimizations="basic")
    repl_h, reduced_h = sp.cse([_simplify(h)], symbols=sp.numbered_symbols("t"))
    cp, pp = tb.RealTPrinter(), tb.NumpyGenPrinter({"fully_qualified_modules": True})
    c = [HEADER_C]
    py = [HEADER_PY]
    for sym, val in repl:
        c.append(f"    const real_t {sym} = {cp.doprint(val)};\n")
        py.append(f"    {sym} = {pp.doprint(val)}\n")
    for (name, k), val in zip(targets, reduced):
        c.append(f"    {name}[{k}] = {cp.doprint(val)};\n")
        idx = {0: "0, 0", 1: "0, 1", 3: "1, 1"}[k] if name == "M" else str(k)
        py.append(f"    {name}[{idx}] = {pp.doprint(val)}\n")
    c.append("    M[2] = M[1];\n" + UNUSED_C + "}\n\n" + ENERGY_C)
    py.append("    M[1, 0] = M[0, 1]\n    return M, f, Q_ed\n" + ENERGY_PY)
    for sym, val in repl_h:
        c.append(f"    const real_t {sym} = {cp.doprint(val)};\n")
        py.append(f"    {sym} = {pp.doprint(val)}\n")
    c.append(UNUSED_C + f"    return {cp.doprint(reduced_h[0])};\n}}\n\n#endif\n")
    py.append(f"    return {pp.doprint(reduced_h[0])}\n" + RHS_PY)
    return "".join(c), "".join(py)


#: Taylor programs specialized by what the parameters make zero: (name, the FMU variables'
#: values it needs, the substitution); the first that applies is used.
TAYLOR_VARIANTS = [("plain", {"current_modulation": 0.0}, {tb.modulation: 0}),
                   ("general", {}, {})]


def taylor_program(M, f, Q, name, subs):
    """The model's right-hand side for the Taylor integrator: the same CSE'd expressions as
    one_bar_generated.h, the current modulation of model.c, M q'' = f + Q solved."""
    eps_input = sp.Symbol("eps_input", real=True)
    prog = taylor_gen.TaylorProgram(
        name, nu, [(th, "theta"), (ph, "phi"), (thd, "theta_rate"), (phd, "phi_rate")],
        {inc: "inclination", eps_input: "eps", tb.modulation: "current_modulation",
         tb.modulation_peak: "current_modulation_peak"})
    tb.define_trig(prog, [th, ph, nu, inc])
    prog.define(eps, tb.modulated(eps_input, nu).subs(subs))
    exprs = [M[0, 0], M[0, 1], M[1, 1], f[0] + Q[0], f[1] + Q[1]]
    repl, (m00, m01, m11, b0, b1) = sp.cse([_simplify(e) for e in exprs],
                                           symbols=sp.numbered_symbols("w"),
                                           optimizations="basic")
    for sym, val in repl:
        prog.define(sym, val)
    acc = prog.define_solve(sp.Matrix([[m00, m01], [m01, m11]]), [b0, b1], "acc")
    for state, rate in [(th, thd), (ph, phd), (thd, acc[0]), (phd, acc[1])]:
        prog.derivative(state, rate)
    return prog


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="only verify that the committed generated files are up to date")
    args = ap.parse_args(argv)
    lag = one_bar_lagrangian()
    M, f = equations(lag)
    Q = lorentz_generalized_forces()
    h = sp.expand(sum((v * sp.diff(lag, v) for v in qd), sp.S.Zero) - lag)
    run_checks(lag, M, f, Q)
    c_text, py_text = sources(M, f, Q, h)
    taylor_c, taylor_py = taylor_gen.generated_files(
        [(taylor_program(M, f, Q, f"one_bar_{name}", subs), cond)
         for name, cond, subs in TAYLOR_VARIANTS],
        "fmu_src/one_bar/derive.py", "ONE_BAR_TAYLOR_H")
    files = {HERE / "one_bar_generated.h": c_text, HERE / "reference_rhs.py": py_text,
             HERE / "one_bar_taylor.h": taylor_c, HERE / "taylor_program.py": taylor_py}
    return taylor_gen.write_generated(files, args.check)


if __name__ == "__main__":
    sys.exit(main())
