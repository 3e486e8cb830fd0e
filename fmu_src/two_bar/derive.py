"""Equations of motion of the two-bar electrodynamic tether, derived from first principles.

Run ``python fmu_src/two_bar/derive.py`` to re-derive, check and regenerate
``two_bar_generated.h`` (C over ``real_t``) and ``reference_rhs.py`` (numpy, for tests and
benchmarks); ``--check`` only verifies that the committed files are what the derivation
produces.

Derivation (nondimensional: lengths per unit L, masses per unit m_B, time nu = omega t,
energies per unit m_B L^2 omega^2):

* Lagrangian: the per-unit-mass Lagrangian of the orbital frame,
  l = |r'|^2/2 + (x z' - z x') + (3 x^2 - y^2)/2, integrated over the mass elements of bar 1
  (r = s u1, 0 <= s <= Lambda, density delta1/Lambda), bar 2 (r = Lambda u1 + s u2,
  0 <= s <= 1 - Lambda, density delta2/(1 - Lambda)) and the end mass (r = Lambda u1 +
  (1 - Lambda) u2, mass 1).
* Electrodynamic generalized forces: virtual work of the Lorentz force I(s) u_k x B ds on
  each element; the current profile of bar k enters through its moments
  int I ds = I_mk L_k and int s I ds = f_ek I_mk L_k^2 (s measured from the bar's inner end).
* Hinge damping: Rayleigh function D = (c/2) |w2 - w1|^2, w_k = u_k x u_k' (angular velocity
  of bar k relative to the orbital frame, spin about the bar excluded).

Checks (each an assertion): the Lagrangian equals the paper's printed one up to a constant;
the generalized forces equal the paper's printed Q's; the theta1 equation equals the
paper's eq. (2), and its uniform-tether form eq. (6); the eps = 0 linearization has the
frequencies sqrt(3), 2, omega2, sqrt(1 + omega2^2) of the paper's formula; the hinge damping
does no work on unbent motions.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

HERE = pathlib.Path(__file__).resolve().parent


def _load_taylor_gen():
    """fmu_src/common/taylor_gen.py (the Taylor-recurrence generator) as a module."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("taylor_gen",
                                                  HERE.parent / "common" / "taylor_gen.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module          # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


taylor_gen = _load_taylor_gen()

# ---------------------------------------------------------------------------------------
# Symbols
# ---------------------------------------------------------------------------------------
Lam, d1, d2 = sp.symbols("Lambda delta1 delta2", positive=True)
fe2 = sp.Symbol("fe2", positive=True)
c_hinge = sp.Symbol("hinge_damping", nonnegative=True)
eps1, eps2 = sp.symbols("eps1 eps2", real=True)
nu, inc = sp.symbols("nu inclination", real=True)
th1, ph1, th2, ph2 = sp.symbols("theta1 phi1 theta2 phi2", real=True)
th1d, ph1d, th2d, ph2d = sp.symbols("theta1_rate phi1_rate theta2_rate phi2_rate", real=True)
th1dd, ph1dd, th2dd, ph2dd = sp.symbols("theta1_acc phi1_acc theta2_acc phi2_acc", real=True)
q = sp.Matrix([th1, ph1, th2, ph2])
qd = sp.Matrix([th1d, ph1d, th2d, ph2d])
qdd = sp.Matrix([th1dd, ph1dd, th2dd, ph2dd])
s = sp.Symbol("s", nonnegative=True)

# mass-distribution coefficients of the paper (after eq. 5)
A_ = Lam * (3 + d1 + 3 * d2)
B_ = (1 - Lam) * (2 + d2)
C_ = 3 + d1 + d2


def bar_direction(theta, phi):
    """u = (c phi c theta, -s phi, c phi s theta) in the orbital frame (x zenith, y = -h)."""
    return sp.Matrix([sp.cos(phi) * sp.cos(theta), -sp.sin(phi), sp.cos(phi) * sp.sin(theta)])


def time_derivative(expr):
    """d/dnu of an expression in q (no explicit nu dependence)."""
    return sum((sp.diff(expr, qk) * qdk for qk, qdk in zip(q, qd)), sp.S.Zero)


def point_lagrangian(r):
    """Per-unit-mass Lagrangian l in the orbital frame (omega = 1)."""
    x, y, z = r
    rd = r.applyfunc(time_derivative)
    xd, _, zd = rd
    return rd.dot(rd) / 2 + (x * zd - z * xd) + (3 * x**2 - y**2) / 2


u1 = bar_direction(th1, ph1)
u2 = bar_direction(th2, ph2)
# field of the non-tilted dipole in the orbital frame, per unit mu_m / a^3
b_field = sp.Matrix([-2 * sp.sin(inc) * sp.sin(nu), -sp.cos(inc), sp.sin(inc) * sp.cos(nu)])


# ---------------------------------------------------------------------------------------
# Trigonometric polynomials: canonical form for symbolic identity checks
# ---------------------------------------------------------------------------------------
_ANGLES = [th1, ph1, th2, ph2, nu, inc]
_SIN = sp.symbols("S_th1 S_ph1 S_th2 S_ph2 S_nu S_i")
_COS = sp.symbols("C_th1 C_ph1 C_th2 C_ph2 C_nu C_i")


# current modulated at twice the orbital frequency (the paper's plasma density), as in
# model.c: eps (1 + current_modulation cos 2 (nu - current_modulation_peak))
modulation = sp.Symbol("current_modulation", real=True)
modulation_peak = sp.Symbol("current_modulation_peak", real=True)


def modulated(eps, time):
    return eps * (1 + modulation * sp.cos(2 * (time - modulation_peak)))


def define_trig(program, angles):
    """The S_x, C_x symbols of the angles as sin x, cos x in a Taylor program."""
    for a in angles:
        k = _ANGLES.index(a)
        program.define(_SIN[k], sp.sin(a))
        program.define(_COS[k], sp.cos(a))


def trig_canonical(expr):
    """Canonical form of a polynomial in sin/cos of the angles (and anything else):
    every sin^2 is replaced by 1 - cos^2, so two expressions are identical iff their
    canonical forms are equal."""
    e = sp.expand(sp.expand_trig(sp.expand(expr)))
    e = e.subs({sp.sin(a): S for a, S in zip(_ANGLES, _SIN)})
    e = e.subs({sp.cos(a): C for a, C in zip(_ANGLES, _COS)})
    gens = list(_SIN) + list(_COS)
    poly = sp.Poly(sp.expand(e), *gens)
    n = len(_SIN)
    out = sp.S.Zero
    for monom, coeff in poly.terms():
        term = sp.S.One
        for k, g in enumerate(gens):
            p = monom[k]
            if k < n:  # sin: S^p = S^(p mod 2) (1 - C^2)^(p // 2)
                term *= g ** (p % 2) * (1 - gens[k + n] ** 2) ** (p // 2)
            else:
                term *= g**p
        out += coeff * sp.expand(term)
    # collect on the trig monomials; each coefficient (a rational function of the
    # parameters, polynomial in rates) in lowest terms
    poly = sp.Poly(sp.expand(out), *gens)
    return sum((sp.cancel(sp.together(c)) * sp.Mul(*[g**p for g, p in zip(gens, m)])
                for m, c in poly.terms()), sp.S.Zero)


def assert_identity(lhs, rhs, what):
    diff = trig_canonical(lhs - rhs)
    if diff != 0:
        raise AssertionError(f"{what}: difference is {sp.factor(diff)}")
    print(f"  ok: {what}")


# ---------------------------------------------------------------------------------------
# First-principles Lagrangian and generalized forces
# ---------------------------------------------------------------------------------------
def two_bar_lagrangian():
    """Integral of l over bar 1, bar 2 and the end mass (units m_B L^2 omega^2)."""
    l_bar1 = point_lagrangian(s * u1)
    l_bar2 = point_lagrangian(Lam * u1 + s * u2)
    l_end = point_lagrangian(Lam * u1 + (1 - Lam) * u2)
    lag = (d1 / Lam) * sp.integrate(sp.expand(l_bar1), (s, 0, Lam))
    lag += (d2 / (1 - Lam)) * sp.integrate(sp.expand(l_bar2), (s, 0, 1 - Lam))
    lag += l_end
    return sp.expand(lag)


def lorentz_generalized_forces():
    """Q_q from the virtual work sum_k int I_k(s) (u_k x B) . dr/dq ds, in units m_B L^2
    omega^2, with the currents expressed through eps1, eps2 (f_e1 cancels)."""
    # current moments in units mu m_B / mu_m (lengths per unit L):
    # eps_k = 3 f_ek I_mk mu_m / ((m_T + 3 m_B) mu)  =>  f_ek I_mk = eps_k C / 3
    I_m1_fe1 = eps1 * C_ / 3          # f_e1 I_m1
    I_m2 = eps2 * C_ / (3 * fe2)      # I_m2
    bars = [  # (point r(s), direction, moment of order 0, moment of order 1)
        (s * u1, u1, None, I_m1_fe1 * Lam**2),   # order 0 does no virtual work (r(0) = O)
        (Lam * u1 + s * u2, u2, I_m2 * (1 - Lam), fe2 * I_m2 * (1 - Lam) ** 2),
    ]
    Q = sp.zeros(4, 1)
    for r, u, mom0, mom1 in bars:
        force_dir = u.cross(b_field)
        for j, qj in enumerate(q):
            integrand = sp.Poly(sp.expand(force_dir.dot(r.diff(qj))), s)
            c1 = integrand.coeff_monomial(s)
            c0 = integrand.coeff_monomial(1)
            Q[j] += c1 * mom1 + (c0 * mom0 if mom0 is not None else 0)
            if mom0 is None:
                assert c0 == 0
    return Q


def hinge_damping_forces():
    """Q = -dD/dq', D = (c/2) |u2 x u2' - u1 x u1'|^2."""
    w1 = u1.cross(u1.applyfunc(time_derivative))
    w2 = u2.cross(u2.applyfunc(time_derivative))
    w_rel = w2 - w1
    D = c_hinge * w_rel.dot(w_rel) / 2
    return sp.Matrix([-sp.diff(D, v) for v in qd]), D


def equations_of_motion(lag):
    """M(q) q'' = f(q, q'): M = d2L/dq'dq', f = dL/dq - (d2L/dq'dq) q'."""
    M = sp.Matrix(4, 4, lambda i, j: sp.diff(lag, qd[i], qd[j]))
    p = sp.Matrix([sp.diff(lag, v) for v in qd])
    # d/dnu p = M q'' + (dp/dq) q'; time_derivative() gives the second part
    f = sp.Matrix([sp.diff(lag, q[i]) - time_derivative(p[i]) for i in range(4)])
    return M, f


def jacobi_integral(lag):
    """h = sum q' dL/dq' - L (conserved at eps = 0)."""
    return sp.expand(sum((v * sp.diff(lag, v) for v in qd), sp.S.Zero) - lag)


# ---------------------------------------------------------------------------------------
# Checks against the paper
# ---------------------------------------------------------------------------------------
def paper_lagrangian():
    """The paper's printed Lagrangian (readable), nondimensionalized (m -> delta, L1 ->
    Lambda, L2 -> 1 - Lambda, m_B -> 1, divided by m_B L^2 omega^2)."""
    c, sn = sp.cos, sp.sin
    bracket2 = ph2d**2 + c(ph2) ** 2 * ((1 + th2d) ** 2 + 3 * c(th2) ** 2)
    bracket1 = ph1d**2 + c(ph1) ** 2 * ((1 + th1d) ** 2 + 3 * c(th1) ** 2)
    cross = (c(ph1) * c(ph2) * c(th2 - th1) * (th1d * th2d + th1d + th2d)
             - c(ph1) * sn(ph2) * sn(th2 - th1) * ph2d * (th1d + 1)
             + sn(ph1) * c(ph2) * sn(th2 - th1) * ph1d * (th2d + 1)
             + (c(ph1) * c(ph2) + sn(ph1) * sn(ph2) * c(th2 - th1)) * ph1d * ph2d
             + 3 * c(ph1) * c(ph2) * c(th1) * c(th2) - sn(ph1) * sn(ph2))
    return (sp.Rational(1, 6) * (d2 + 3) * (1 - Lam) ** 2 * bracket2
            + sp.Rational(1, 6) * (d1 + 3 * d2 + 3) * Lam**2 * bracket1
            + sp.Rational(1, 2) * (d2 + 2) * Lam * (1 - Lam) * cross)


def paper_generalized_forces():
    """The paper's printed Q's, nondimensionalized the same way (currents as above)."""
    c, sn = sp.cos, sp.sin
    bx, by, bz = b_field
    fe1Im1 = eps1 * C_ / 3
    Im2 = eps2 * C_ / (3 * fe2)
    L1, L2 = Lam, 1 - Lam
    Qt1 = (fe1Im1 * L1**2 * c(ph1) * (sn(ph1) * (bx * c(th1) + bz * sn(th1)) + by * c(ph1))
           + Im2 * L1 * L2 * c(ph1) * (sn(ph2) * (bx * c(th1) + bz * sn(th1))
                                        + by * c(ph2) * c(th2 - th1)))
    Qp1 = (-fe1Im1 * L1**2 * (bx * sn(th1) - bz * c(th1))
           + Im2 * L1 * L2 * (by * c(ph2) * sn(ph1) * sn(th2 - th1)
                              - (bx * sn(th1) - bz * c(th1)) * sn(ph1) * sn(ph2)
                              - (bx * sn(th2) - bz * c(th2)) * c(ph1) * c(ph2)))
    Qt2 = fe2 * Im2 * L2**2 * c(ph2) * (sn(ph2) * (bx * c(th2) + bz * sn(th2)) + by * c(ph2))
    Qp2 = -fe2 * Im2 * L2**2 * (bx * sn(th2) - bz * c(th2))
    return sp.Matrix([Qt1, Qp1, Qt2, Qp2])


def paper_eq2():
    """The paper's eq. (2) (theta1 equation), as printed."""
    c, sn = sp.cos, sp.sin
    si, ci, snu, cnu = sn(inc), c(inc), sn(nu), c(nu)
    return (A_ * c(ph1) * th1dd + sp.Rational(3, 2) * B_ * c(th2 - th1) * c(ph2) * th2dd
            - sp.Rational(3, 2) * B_ * sn(th2 - th1) * sn(ph2) * ph2dd
            - 2 * A_ * sn(ph1) * ph1d * (1 + th1d)
            - 3 * B_ * sn(ph2) * c(th2 - th1) * ph2d * (1 + th2d)
            - sp.Rational(3, 2) * B_ * sn(th2 - th1) * c(ph2) * (th2d**2 + 2 * th2d + ph2d**2)
            + sn(th1) * (3 * A_ * c(th1) * c(ph1) + sp.Rational(9, 2) * B_ * c(th2) * c(ph2))
            + eps1 * Lam * C_ * (si * sn(ph1) * (2 * c(th1) * snu - sn(th1) * cnu) + ci * c(ph1))
            + (eps2 / fe2) * C_ * (1 - Lam) * (si * sn(ph2) * (2 * c(th1) * snu - sn(th1) * cnu)
                                              + ci * c(ph2) * c(th2 - th1)))


def paper_eq6(delta):
    """The paper's eq. (6) (uniform tether, theta1 equation); its OCR repeats the term
    -(8/3)R1 s phi1 (1 + theta1') phi1' on two lines: it appears once."""
    c, sn = sp.cos, sp.sin
    si, ci, snu, cnu = sn(inc), c(inc), sn(nu), c(nu)
    R1 = (2 * delta + 3) / (delta + 4)
    R3 = (delta + 3) / (delta + 4)
    eps = eps1
    return (sp.Rational(4, 3) * R1 * c(ph1) * th1dd + c(ph2) * c(th2 - th1) * th2dd
            - sn(ph2) * sn(th2 - th1) * ph2dd
            - sp.Rational(8, 3) * R1 * sn(ph1) * (1 + th1d) * ph1d
            - 2 * sn(ph2) * c(th2 - th1) * ph2d * (1 + th2d)
            - c(ph2) * sn(th2 - th1) * (ph2d**2 + (1 + th2d) ** 2)
            + eps * sp.Rational(4, 3) * R3 * (ci * (c(ph1) + 2 * c(ph2) * c(th2 - th1))
                                              + si * (2 * snu * c(th1) - cnu * sn(th1))
                                              * (2 * sn(ph2) + sn(ph1)))
            + c(ph2) * (3 * sn(th1) * c(th2) + sn(th2 - th1))
            + 4 * R1 * sn(th1) * c(th1) * c(ph1))


def omega2_squared_paper(L, a, b):
    """The paper's eq. (9)."""
    return 3 * (6 + 2 * b + L * b) * ((3 * b + 2 * a) * L + 3 * b + 6) / (
        L * (1 - L) * (3 * b**2 + (12 + 4 * a) * b + 12 * a))


def run_checks(lag, M, f, Q, Qd, D, h):
    print("checks against the paper:")
    constant = trig_canonical(lag - paper_lagrangian())
    assert constant.free_symbols <= {Lam, d1, d2}, constant
    print(f"  ok: first-principles Lagrangian = printed Lagrangian + {sp.factor(constant)}")
    Qp = paper_generalized_forces()
    for k, name in enumerate(["Q_theta1", "Q_phi1", "Q_theta2", "Q_phi2"]):
        assert_identity(Q[k], Qp[k], f"virtual-work {name} = printed {name}")
    residual = M * qdd - f - Q
    ours_eq2 = 3 / (Lam * sp.cos(ph1)) * residual[0]
    # compare cos(phi1) * eq(2): clears the division by cos(phi1)
    assert_identity(sp.cos(ph1) * ours_eq2, sp.cos(ph1) * paper_eq2(),
                    "theta1 equation = paper eq. (2) (times 3 / (Lambda c phi1))")
    delta = sp.Symbol("delta", positive=True)
    uniform = {Lam: sp.Rational(1, 2), d1: delta / 2, d2: delta / 2, fe2: sp.Rational(1, 2),
               eps2: eps1}
    scale = sp.Rational(3, 2) * B_.subs(uniform)
    lhs = sp.cos(ph1) * (ours_eq2.subs(uniform) / scale)
    assert_identity(sp.together(lhs * (delta + 4)), sp.together(
        sp.cos(ph1) * paper_eq6(delta) * (delta + 4)),
        "uniform tether theta1 equation = paper eq. (6)")
    # eps = 0 linearization about the local vertical
    zero = {v: 0 for v in list(q) + list(qd)}
    M0 = M.subs(zero)
    K = -sp.Matrix(4, 4, lambda i, j: sp.diff(f[i], q[j])).subs(zero)
    w2 = omega2_squared_paper(Lam, d1, d2)
    for idx, (lo, hi) in {"in-plane (theta)": (3, w2), "out-of-plane (phi)": (4, 1 + w2)}.items():
        sel = [0, 2] if idx.startswith("in") else [1, 3]
        Mb = M0.extract(sel, sel)
        Kb = K.extract(sel, sel)
        # det(K - w^2 M) = det(M) (w^2 - lo)(w^2 - hi)
        w = sp.Symbol("w2")
        char = sp.expand((Kb - w * Mb).det())
        target = sp.expand(Mb.det() * (w - lo) * (w - hi))
        assert sp.simplify(sp.together(char - target)) == 0, idx
        print(f"  ok: eps = 0 {idx} frequencies^2 = {lo}, paper's omega2^2"
              f"{' + 1' if lo == 4 else ''} (eq. 9)")
    # the paper's linear matrix y'' = (1/K0) [a1 0 a3 0; 0 b2 0 b4; c1 0 c3 0; 0 d2 0 d4] y
    L = Lam
    K0 = 12 * (d1 + d2 + d1 * d2 / 3 + d2**2 / 4)
    printed = {  # a3 reads "9/4 {...}" in the OCR: it is 9/Lambda {...}, the same as b4
        "a1": ((0, 0), -6 / L * (d2 + 3) * (2 * d1 * L + 3 * (1 + L) * d2 + 6)),
        "a3": ((0, 2), 9 / L * ((2 + L) * d2 + 6) * (d2 + 2)),
        "b2": ((1, 1), -1 / L * (16 * L * (d2 + 3) * d1 + 3 * (7 * L + 6) * d2**2
                                 + 6 * (11 * L + 15) * d2 + 108)),
        "b4": ((1, 3), 9 / L * ((2 + L) * d2 + 6) * (d2 + 2)),
        "c1": ((2, 0), 9 / (1 - L) * (d2 + 2) * (2 * d1 * L + 3 * (1 + L) * d2 + 6)),
        "c3": ((2, 2), -6 / (1 - L) * ((2 + L) * d2 + 6) * (3 * d2 + d1 + 3)),
        "d2": ((3, 1), 9 / (1 - L) * (d2 + 2) * (3 * (1 + L) * d2 + 2 * L * d1 + 6)),
        "d4": ((3, 3), -1 / (1 - L) * (3 * (5 * L + 13) * d2**2 + 2 * (L + 8) * d2 * d1
                                       + 12 * (4 - L) * d1 + 6 * (L + 26) * d2 + 108)),
    }
    Y = -M0.LUsolve(K)
    for name, (ij, value) in printed.items():
        assert sp.simplify(Y[ij] * K0 - value) == 0, name
    assert all(Y[i, j] == 0 for i in range(4) for j in range(4) if (i + j) % 2)
    print("  ok: linear matrix = the paper's (1/K0)[a1..d4] (a3 read as 9/Lambda)")
    # gyroscopic coupling at eps = 0 is absent at the vertical (theta and phi decouple)
    G = sp.Matrix(4, 4, lambda i, j: sp.diff(f[i], qd[j])).subs(zero)
    assert sp.simplify(G) == sp.zeros(4, 4)
    # damping: no work on unbent motions (u1 = u2 for all time)
    rigid = {th2: th1, ph2: ph1, th2d: th1d, ph2d: ph1d}
    assert sp.simplify(D.subs(rigid)) == 0
    print("  ok: hinge damping dissipation vanishes when the bars are aligned")
    print("  ok: mass-matrix determinant at the vertical is",
          sp.factor(sp.simplify(M0.det())))


# ---------------------------------------------------------------------------------------
# Code generation
# ---------------------------------------------------------------------------------------
RealTPrinter = taylor_gen.RealTPrinter


class NumpyGenPrinter(NumPyPrinter):
    def _print_Pow(self, expr, rational=False):
        base, exp = expr.as_base_exp()
        if exp.is_Integer:
            n = int(exp)
            b = self.parenthesize(base, 100)
            prod = "*".join([b] * abs(n))
            return prod if n > 0 else f"(1/({prod}))"
        return super()._print_Pow(expr, rational=rational)


def simplify_for_code(expr):
    """Canonical trig form (see trig_canonical), collected on rates, currents and the
    sin/cos of the angles, with factored coefficients: a compact form for the CSE."""
    e = sp.expand(trig_canonical(expr))
    return sp.collect(e, list(qd) + [eps1, eps2, c_hinge] + list(_SIN) + list(_COS),
                      func=sp.factor)


def generate(M, f, Q, Qd, h, D):
    """CSE'd expressions for M (upper triangle), f_conservative, Q_ed, Q_damp, jacobi and
    the dissipation function."""
    outputs = []
    names = []
    for i in range(4):
        for j in range(i, 4):
            outputs.append(M[i, j])
            names.append(("M", i, j))
    for i in range(4):
        outputs.append(f[i]); names.append(("f", i))
    for i in range(4):
        outputs.append(Q[i]); names.append(("Q_ed", i))
    for i in range(4):
        outputs.append(Qd[i]); names.append(("Q_damp", i))
    exprs = [simplify_for_code(e) for e in outputs]
    repl, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("t"), optimizations="basic")
    repl_h, reduced_h = sp.cse([simplify_for_code(h), simplify_for_code(2 * D)],
                               symbols=sp.numbered_symbols("t"), optimizations="basic")
    return (repl, reduced, names), (repl_h, reduced_h)


C_HEADER = """\
/* GENERATED by fmu_src/two_bar/derive.py -- do not edit; regenerate with
 *     python fmu_src/two_bar/derive.py
 * Two-bar electrodynamic tether, nondimensional (lengths per unit L, masses per unit m_B,
 * time nu, energies per unit m_B L^2 omega^2). S_x = sin x, C_x = cos x. Written over
 * real_t (double and double complex builds), integer powers as products. */
#ifndef TWO_BAR_GENERATED_H
#define TWO_BAR_GENERATED_H

#include "scalar.h"

/* Mass matrix M (row-major 4x4), conservative right-hand side f (gravity gradient,
 * inertial and velocity terms), electrodynamic generalized forces Q_ed (for the given,
 * already modulated eps1, eps2) and hinge-damping generalized forces Q_damp, for
 * q = (theta1, phi1, theta2, phi2): M q'' = f + Q_ed + Q_damp. */
static void two_bar_equations(const real_t q[4], const real_t qd[4], real_t Lambda,
                              real_t delta1, real_t delta2, real_t fe2, real_t hinge_damping,
                              real_t S_i, real_t C_i, real_t S_nu, real_t C_nu,
                              real_t eps1, real_t eps2,
                              real_t M[16], real_t f[4], real_t Q_ed[4], real_t Q_damp[4])
{
"""

C_ENERGY = """\
/* Jacobi integral h = T2 - U (energy in the orbital frame, conserved at eps = 0 without
 * damping) and the hinge dissipation rate 2 D. */
static void two_bar_energy(const real_t q[4], const real_t qd[4], real_t Lambda,
                           real_t delta1, real_t delta2, real_t hinge_damping,
                           real_t *jacobi, real_t *dissipation)
{
"""

TRIG_PROLOGUE = """\
    const real_t theta1 = q[0], phi1 = q[1], theta2 = q[2], phi2 = q[3];
    const real_t theta1_rate = qd[0], phi1_rate = qd[1], theta2_rate = qd[2],
                 phi2_rate = qd[3];
    const real_t S_th1 = sin(theta1), C_th1 = cos(theta1), S_ph1 = sin(phi1),
                 C_ph1 = cos(phi1);
    const real_t S_th2 = sin(theta2), C_th2 = cos(theta2), S_ph2 = sin(phi2),
                 C_ph2 = cos(phi2);
"""


def c_source(gen_eq, gen_energy):
    pr = RealTPrinter()
    repl, reduced, names = gen_eq
    used = set()
    for e in list(reduced) + [v for _, v in repl]:
        used |= {str(x) for x in e.free_symbols}
    lines = [C_HEADER, TRIG_PROLOGUE]
    for sym, val in repl:
        lines.append(f"    const real_t {sym} = {pr.doprint(val)};\n")
    for name, val in zip(names, reduced):
        if name[0] == "M":
            i, j = name[1], name[2]
            lines.append(f"    M[{4 * i + j}] = {pr.doprint(val)};\n")
            if i != j:
                lines.append(f"    M[{4 * j + i}] = M[{4 * i + j}];\n")
        else:
            lines.append(f"    {name[0]}[{name[1]}] = {pr.doprint(val)};\n")
    lines.append(_unused_casts(["theta1", "phi1", "theta2", "phi2", "theta1_rate",
                                "phi1_rate", "theta2_rate", "phi2_rate", "S_th1", "C_th1",
                                "S_ph1", "C_ph1", "S_th2", "C_th2", "S_ph2", "C_ph2"]))
    lines.append("}\n\n")
    repl_h, reduced_h = gen_energy
    lines.append(C_ENERGY)
    lines.append(TRIG_PROLOGUE)
    for sym, val in repl_h:
        lines.append(f"    const real_t {sym} = {pr.doprint(val)};\n")
    lines.append(f"    *jacobi = {pr.doprint(reduced_h[0])};\n")
    lines.append(f"    *dissipation = {pr.doprint(reduced_h[1])};\n")
    lines.append(_unused_casts(["theta1", "phi1", "theta2", "phi2", "theta1_rate",
                                "phi1_rate", "theta2_rate", "phi2_rate", "S_th1", "C_th1",
                                "S_ph1", "C_ph1", "S_th2", "C_th2", "S_ph2", "C_ph2"]))
    lines.append("}\n\n#endif\n")
    return "".join(lines)


def _unused_casts(names):
    """(void) casts for the prologue's names (not all are used by every function)."""
    lines, line = [], "   "
    for n in names:
        item = f" (void){n};"
        if len(line) + len(item) > 92:
            lines.append(line)
            line = "   "
        line += item
    return "\n".join(lines + [line]) + "\n"


PY_HEADER = '''\
"""GENERATED by fmu_src/two_bar/derive.py -- do not edit; regenerate with
    python fmu_src/two_bar/derive.py

Numpy right-hand side of the two-bar tether equations (the same sympy expressions as
two_bar_generated.h), for tests and benchmarks. Not used by the package itself.
State x = (theta1, phi1, theta2, phi2, theta1', phi1', theta2', phi2'), time nu.
"""

import numpy as np


def equations(q, qd, Lambda, delta1, delta2, fe2, hinge_damping, S_i, C_i, S_nu, C_nu,
              eps1, eps2):
    """M (4x4), f, Q_ed, Q_damp with M q'' = f + Q_ed + Q_damp."""
    theta1, phi1, theta2, phi2 = q
    theta1_rate, phi1_rate, theta2_rate, phi2_rate = qd
    S_th1, C_th1, S_ph1, C_ph1 = np.sin(theta1), np.cos(theta1), np.sin(phi1), np.cos(phi1)
    S_th2, C_th2, S_ph2, C_ph2 = np.sin(theta2), np.cos(theta2), np.sin(phi2), np.cos(phi2)
    M = np.empty((4, 4))
    f = np.empty(4)
    Q_ed = np.empty(4)
    Q_damp = np.empty(4)
'''

PY_ENERGY = '''

def energy(q, qd, Lambda, delta1, delta2, hinge_damping):
    """Jacobi integral (units m_B L^2 omega^2) and hinge dissipation rate 2 D."""
    theta1, phi1, theta2, phi2 = q
    theta1_rate, phi1_rate, theta2_rate, phi2_rate = qd
    S_th1, C_th1, S_ph1, C_ph1 = np.sin(theta1), np.cos(theta1), np.sin(phi1), np.cos(phi1)
    S_th2, C_th2, S_ph2, C_ph2 = np.sin(theta2), np.cos(theta2), np.sin(phi2), np.cos(phi2)
'''

PY_RHS = '''

def rhs(nu, x, eps1=0.0, eps2=0.0, Lambda=1.0 / 3.0, delta1=10.0 / 20.4, delta2=2.0 / 20.4,
        inclination=0.0, fe2=0.5, hinge_damping=0.0, current_modulation=0.0,
        current_modulation_peak=np.pi / 2):
    """x' at nu (the model's equations, same parameters as the TwoBarTether FMU)."""
    x = np.asarray(x, dtype=float)
    modulation = 1.0 + current_modulation * np.cos(2.0 * (nu - current_modulation_peak))
    M, f, Q_ed, Q_damp = equations(x[:4], x[4:], Lambda, delta1, delta2, fe2, hinge_damping,
                                   np.sin(inclination), np.cos(inclination), np.sin(nu),
                                   np.cos(nu), eps1 * modulation, eps2 * modulation)
    return np.concatenate([x[4:], np.linalg.solve(M, f + Q_ed + Q_damp)])
'''


def py_source(gen_eq, gen_energy):
    pr = NumpyGenPrinter({"fully_qualified_modules": True})
    repl, reduced, names = gen_eq
    lines = [PY_HEADER]
    for sym, val in repl:
        lines.append(f"    {sym} = {pr.doprint(val)}\n")
    for name, val in zip(names, reduced):
        if name[0] == "M":
            i, j = name[1], name[2]
            lines.append(f"    M[{i}, {j}] = {pr.doprint(val)}\n")
            if i != j:
                lines.append(f"    M[{j}, {i}] = M[{i}, {j}]\n")
        else:
            lines.append(f"    {name[0]}[{name[1]}] = {pr.doprint(val)}\n")
    lines.append("    return M, f, Q_ed, Q_damp\n")
    repl_h, reduced_h = gen_energy
    lines.append(PY_ENERGY)
    for sym, val in repl_h:
        lines.append(f"    {sym} = {pr.doprint(val)}\n")
    lines.append(f"    jacobi = {pr.doprint(reduced_h[0])}\n")
    lines.append(f"    dissipation = {pr.doprint(reduced_h[1])}\n")
    lines.append("    return jacobi, dissipation\n")
    lines.append(PY_RHS)
    return "".join(lines)


#: Taylor programs specialized by what the parameters make zero: (name, the FMU variables'
#: values it needs, the substitution); the first that applies is used. The defaults: no
#: current modulation, no hinge damping.
TAYLOR_VARIANTS = [("plain", {"current_modulation": 0.0, "hinge_damping": 0.0},
                    {modulation: 0, c_hinge: 0}),
                   ("general", {}, {})]


def taylor_program(gen_eq, name, subs):
    """The model's right-hand side for the Taylor integrator: the CSE'd expressions of
    two_bar_generated.h, the current modulation of model.c, M q'' = f + Q_ed + Q_damp
    solved by elimination (M is positive definite)."""
    repl, reduced, names = gen_eq
    eps_inputs = sp.symbols("eps1_input eps2_input", real=True)
    prog = taylor_gen.TaylorProgram(
        name, nu, [(th1, "theta1"), (ph1, "phi1"), (th2, "theta2"), (ph2, "phi2"),
                   (th1d, "theta1_rate"), (ph1d, "phi1_rate"), (th2d, "theta2_rate"),
                   (ph2d, "phi2_rate")],
        {Lam: "Lambda", d1: "delta1", d2: "delta2", fe2: "fe2", c_hinge: "hinge_damping",
         inc: "inclination", modulation: "current_modulation",
         modulation_peak: "current_modulation_peak", eps_inputs[0]: "eps1",
         eps_inputs[1]: "eps2"})
    define_trig(prog, _ANGLES)
    for e_sym, e_in in zip((eps1, eps2), eps_inputs):
        prog.define(e_sym, modulated(e_in, nu).subs(subs))
    for sym, val in repl:
        prog.define(sym, val.subs(subs))
    value = dict(zip(names, [v.subs(subs) for v in reduced]))
    M = sp.Matrix(4, 4, lambda i, j: value[("M", min(i, j), max(i, j))])
    rhs = [value[("f", i)] + value[("Q_ed", i)] + value[("Q_damp", i)] for i in range(4)]
    acc = prog.define_solve(M, rhs, "acc")
    for state, rate in zip(list(q) + list(qd), list(qd) + acc):
        prog.derivative(state, rate)
    return prog


def derive():
    """Lagrangian, equations of motion, forces and Jacobi integral (sympy)."""
    lag = two_bar_lagrangian()
    M, f = equations_of_motion(lag)
    Q = lorentz_generalized_forces()
    Qd, D = hinge_damping_forces()
    h = jacobi_integral(lag)
    return lag, M, f, Q, Qd, D, h


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="only verify that the committed generated files are up to date")
    ap.add_argument("--skip-paper-checks", action="store_true")
    args = ap.parse_args(argv)
    lag, M, f, Q, Qd, D, h = derive()
    if not args.skip_paper_checks:
        run_checks(lag, M, f, Q, Qd, D, h)
    gen_eq, gen_energy = generate(M, f, Q, Qd, h, D)
    taylor_c, taylor_py = taylor_gen.generated_files(
        [(taylor_program(gen_eq, f"two_bar_{name}", subs), cond)
         for name, cond, subs in TAYLOR_VARIANTS],
        "fmu_src/two_bar/derive.py", "TWO_BAR_TAYLOR_H")
    files = {HERE / "two_bar_generated.h": c_source(gen_eq, gen_energy),
             HERE / "reference_rhs.py": py_source(gen_eq, gen_energy),
             HERE / "two_bar_taylor.h": taylor_c, HERE / "taylor_program.py": taylor_py}
    stale = [p.name for p, text in files.items()
             if not p.exists() or p.read_text() != text]
    if args.check:
        if stale:
            print("out of date:", ", ".join(stale))
            return 1
        print("generated files are up to date")
        return 0
    for p, text in files.items():
        p.write_text(text)
    print("wrote", ", ".join(p.name for p in files), "(changed: " + (", ".join(stale) or "none")
          + ")")
    # regeneration is deterministic: a second generation reproduces the text
    again = generate(M, f, Q, Qd, h, D)
    assert c_source(*again) == files[HERE / "two_bar_generated.h"], "non-deterministic output"
    return 0


if __name__ == "__main__":
    sys.exit(main())
