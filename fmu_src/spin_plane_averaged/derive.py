"""Right-hand side of the spin-averaged model (SpinPlaneAveraged, README.md "Averaged
equations"), written once in sympy and generated into

* ``spin_plane_averaged_generated.h``: the equations over ``real_t``, used by model.c for
  the derivatives and the torque outputs;
* ``spin_plane_averaged_taylor.h``: their Taylor recurrences (cs_integrator = taylor);
* ``taylor_program.py``: the same programs as data (tests, benchmarks).

Run ``python fmu_src/spin_plane_averaged/derive.py`` (``--check``: only verify the
committed files). The orbit frame and the dipole are those of
``../spinning_tether/derive.py``.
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
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


st = _load("spinning_tether_derive", HERE.parent / "spinning_tether" / "derive.py")
taylor_gen = st.taylor_gen
dot, vec, invariant = st.dot, st.vec, taylor_gen.invariant
inc, ecc, tilt, eps_per_ampere = st.inc, st.ecc, st.tilt, st.eps_per_ampere
current = st.current
current_c, current_s = sp.symbols("current_cos2phi current_sin2phi", real=True)
S_i, C_i, S_nu, C_nu = st.S_i, st.C_i, st.S_nu, st.C_nu
S_tilt, C_tilt, S_alpha, C_alpha = st.S_tilt, st.C_tilt, st.S_alpha, st.C_alpha
# the node of the spin plane, e1 = (cos theta, sin theta, 0) (model.c: pole-safe)
E1x, E1y = sp.symbols("E1x E1y", real=True)

CONSTRAINT_RATE = 1

k = vec("k_x k_y k_z")
spin = sp.Symbol("spin_rate", real=True)
nu = sp.Symbol("nu", real=True)           # the FMU time
STATES = [(k[0], "k_x"), (k[1], "k_y"), (k[2], "k_z"), (spin, "spin_rate")]


def equations(subs=None):
    """(definitions, derivatives, torque_gg, torque_ed) as in ../spinning_tether/derive.py:
    the averaged torques are per unit nu (T = <M> dtau/dnu)."""
    subs = subs or {}
    defs = []

    def let(name, expr):
        value = sp.sympify(expr).subs(subs)
        if value.is_Number:
            return value
        sym = sp.Symbol(name, real=True)
        defs.append((sym, value))
        return sym

    def let_vector(name, vector):
        return sp.Matrix([let(f"{name}_{c}", x) for c, x in zip("xyz", vector)])

    # |k|^2 = 1, a first integral of dk/dnu = k x w; the dynamics uses n = k/|k|
    r2 = let("r2", invariant(dot(k, k)))
    inv2 = let("inv2", 1 / r2)
    inv = let("inv", 1 / sp.sqrt(r2))
    u_expr, ar_expr, um = st.spin_frame()
    u = let_vector("u", u_expr)
    ar = let("ar", ar_expr)
    Kt = let("Kt", 3 * ar / sp.sqrt(1 - ecc**2))       # K dtau/dnu
    # gravity gradient averaged over phi: -(Kt/2)(n.u)(n x u)
    g = let("g", -Kt / 2 * inv2 * dot(k, u))
    torque_gg = let_vector("torque_gg", g * k.cross(u))
    # electrodynamic, for I(phi) = I0 + I_c cos 2phi + I_s sin 2phi: harmonics 0 and 2
    eps_a = let("eps_a", eps_per_ampere * Kt / 3)
    e0, ec, es = (let(name, eps_a * I) for name, I in
                  [("e0", current), ("ec", current_c), ("es", current_s)])
    if (e0, ec, es) == (0, 0, 0):
        torque_ed = sp.zeros(3, 1)
    else:
        umu = let("umu", dot(um, u))
        b = let_vector("b", um - 3 * umu * u)
        nb = let("nb", inv2 * dot(k, b))
        torque_ed = -e0 / 2 * (b + nb * k)
        if (ec, es) != (0, 0):
            e1 = sp.Matrix([E1x, E1y, 0])
            e2 = let_vector("e2", inv * k.cross(e1))
            b1, b2 = let("b1", dot(b, e1)), let("b2", dot(b, e2))
            torque_ed += ec / 4 * (b1 * e1 - b2 * e2) + es / 4 * (b1 * e2 + b2 * e1)
        torque_ed = let_vector("torque_ed", torque_ed)
    T = torque_gg + torque_ed
    kT = let("kT", dot(k, T))
    # dk/dnu = k x ((T x n)/Omega) = (|k|^2 T - (k.T) k)/(|k| Omega)
    d_k = inv / spin * (r2 * T - kT * k) + CONSTRAINT_RATE * (1 - r2) * k
    d_spin = inv * kT
    out = [list(d_k) + [d_spin], list(torque_gg), list(torque_ed)]
    return [defs] + [[sp.sympify(x).subs(subs) for x in group] for group in out]


#: Taylor programs specialized by what the parameters and inputs make zero: (name, the FMU
#: variables' values it needs, the substitution); the first that applies is used.
_NO_HARMONICS = {"current_cos2phi": 0.0, "current_sin2phi": 0.0}
VARIANTS = [("gg", {"current": 0.0, **_NO_HARMONICS}, {current: 0, current_c: 0, current_s: 0}),
            ("aligned_dc", {"dipole_tilt": 0.0, **_NO_HARMONICS},
             {S_tilt: 0, C_tilt: 1, current_c: 0, current_s: 0}),
            ("general", {}, {})]


def taylor_program(name, subs):
    dipole_ra0, ratio = sp.symbols("dipole_ra0 earth_rotation_ratio", real=True)
    tau = sp.Symbol("tau", real=True)
    prog = taylor_gen.TaylorProgram(
        name, nu, STATES,
        {inc: "inclination", ecc: "eccentricity", tilt: "dipole_tilt",
         eps_per_ampere: "eps_per_ampere", current: "current", current_c: "current_cos2phi",
         current_s: "current_sin2phi", dipole_ra0: "dipole_ra0",
         ratio: "earth_rotation_ratio"})
    for S, C, angle in [(S_i, C_i, inc), (S_nu, C_nu, nu), (S_tilt, C_tilt, tilt)]:
        prog.define(S, sp.sin(angle))
        prog.define(C, sp.cos(angle))
    # the dipole turns with the Earth: alpha = ratio tau(nu) + ra0, tau the mean anomaly
    # (closed form at the expansion point; dtau/dnu = 1/((a/r)^2 sqrt(1 - e^2)))
    ar = (1 + ecc * C_nu) / (1 - ecc**2)
    tau_of_nu = sp.Function("tau_of_true_anomaly")(nu, ecc)
    prog.integral(tau, tau_of_nu, 1 / (ar**2 * sp.sqrt(1 - ecc**2)))
    prog.define(S_alpha, sp.sin(ratio * tau + dipole_ra0))
    prog.define(C_alpha, sp.cos(ratio * tau + dipole_ra0))
    sb = sp.sqrt(k[0]**2 + k[1]**2)
    prog.define(E1x, -k[1] / sb)
    prog.define(E1y, k[0] / sb)
    defs, derivatives, _, _ = equations(subs)
    for sym, expr in defs:
        prog.define(sym, expr)
    for (state, _), d in zip(STATES, derivatives):
        prog.derivative(state, d)
    return prog


C_HEADER = """\
/* GENERATED by fmu_src/spin_plane_averaged/derive.py -- do not edit; regenerate with
 *     python fmu_src/spin_plane_averaged/derive.py
 * The spin-averaged equations (README.md "Averaged equations"), over real_t (double and
 * complex-step builds), integer powers as products. */
#ifndef SPIN_PLANE_AVERAGED_GENERATED_H
#define SPIN_PLANE_AVERAGED_GENERATED_H

#include "model_api.h"

/* The derivatives of the states (per unit nu), written to v[VR_der_*], and the averaged
 * torques per unit nu, at the states, parameters and inputs in v and the FMU time nu; the
 * dipole's right ascension enters as S_alpha, C_alpha, the node of the spin plane as
 * e1 = (E1x, E1y, 0). */
static void spin_plane_averaged_equations(real_t *v, real_t nu, real_t S_alpha,
                                          real_t C_alpha, real_t E1x, real_t E1y,
                                          real_t torque_gg[3], real_t torque_ed[3])
{
"""


def read_variables(symbols, indent="    "):
    """``const real_t name = v[VR_name];`` for FMU variables used as symbols."""
    return "".join(f"{indent}const real_t {sym} = v[VR_{sym}];\n" for sym in symbols)


def trig_prologue(pairs, indent="    "):
    return "".join(f"{indent}const real_t {S} = sin({angle}), {C} = cos({angle});\n"
                   for S, C, angle in pairs)


def c_source():
    defs, derivatives, torque_gg, torque_ed = equations()
    variables = [sym for sym, _ in STATES] + [inc, ecc, tilt, eps_per_ampere, current,
                                             current_c, current_s]
    out = [C_HEADER, read_variables(variables),
           trig_prologue([(S_i, C_i, inc), (S_nu, C_nu, nu), (S_tilt, C_tilt, tilt)])]
    assignments = [(f"v[VR_der_{var}]", d) for (_, var), d in zip(STATES, derivatives)]
    assignments += [(f"torque_gg[{j}]", e) for j, e in enumerate(torque_gg)]
    assignments += [(f"torque_ed[{j}]", e) for j, e in enumerate(torque_ed)]
    out.append(taylor_gen.real_t_statements(defs, assignments))
    out.append("}\n\n#endif\n")
    return "".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="only verify that the committed generated files are up to date")
    args = ap.parse_args(argv)
    taylor_c, taylor_py = taylor_gen.generated_files(
        [(taylor_program(f"spin_plane_averaged_{name}", subs), cond)
         for name, cond, subs in VARIANTS],
        "fmu_src/spin_plane_averaged/derive.py", "SPIN_PLANE_AVERAGED_TAYLOR_H")
    files = {HERE / "spin_plane_averaged_generated.h": c_source(),
             HERE / "spin_plane_averaged_taylor.h": taylor_c,
             HERE / "taylor_program.py": taylor_py}
    return taylor_gen.write_generated(files, args.check)


if __name__ == "__main__":
    sys.exit(main())
