"""Taylor-series code from a sympy right-hand side: the recurrences of automatic
differentiation, generated as C (a development tool of the models' derive.py scripts;
sympy is needed only to regenerate, never to build).

For x' = f(t, x) the normalized Taylor coefficients x_[k] = x^(k)(t)/k! follow from
x_[k+1] = f_[k]/(k+1), and f_[k] from the coefficients of every intermediate quantity of
f, each by a rule of its operation (Moore 1966; Jorba & Zou 2005, Exp. Math. 14):

    c = a b          c_k = sum_{j=0..k} a_j b_{k-j}
    c = a / b        c_k = (a_k - sum_{j=1..k} b_j c_{k-j}) / b_0
    c = sqrt(a)      c_k = (a_k - sum_{j=1..k-1} c_j c_{k-j}) / (2 c_0)
    c = a^e          c_k = sum_{j=0..k-1} (e (k-j) - j) a_{k-j} c_j / (k a_0)
    s, c = sin a, cos a
                     s_k = sum_{j=1..k} j a_j c_{k-j} / k,  c_k = -sum j a_j s_{k-j} / k

(a root of a quantity that is zero at the expansion point has no series: it is kept at
zero over the step). An expression is split into such elementary operations once (a DAG: shared
subexpressions are computed once); quantities that depend only on parameters and inputs
(constant over a step) are computed once, before the recurrences, and multiply as scalars;
polynomials in t (t itself: degree 1) shorten the sums. Functions whose derivative is
algebraic but that have no rule here (atan2, ...) enter as integrals: their value at the
expansion point in closed form, their derivative as an expression (``integral``).
Piecewise-constant quantities (``frozen_sign``, ``floor``) are frozen at the expansion point: a
step must not cross their jumps (the models use them only where that holds). So are first
integrals of the exact flow (``invariant``, e.g. |iB|^2): their higher coefficients vanish
on the exact solution, so the recurrences need not carry them.

The same program is written out as data (``table()``): the benchmarks build the identical
system for other integrators (heyoka) from it, and tests evaluate it against the model's C
right-hand side.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp
from sympy.printing.c import C99CodePrinter


#: sums per loop over j (more would not stay in registers)
ACCUMULATORS = 8


class frozen_sign(sp.Function):
    """sign(x) with sign(0) = +1, constant over an integrator step (frozen at the expansion
    point): for selections that do not change along a step."""

    nargs = 1


class invariant(sp.Function):
    """x, a first integral of the exact flow (e.g. |iB|^2 = 1): the Taylor program takes
    its value at the expansion point, its higher coefficients being zero on the exact
    solution (they are of the size of the numerical drift); any other use is x itself."""

    nargs = 1


@dataclass
class Node:
    op: str                       # see _RULES in c_source()
    args: tuple = ()              # operand node ids
    data: object = None           # number, variable name, exponent, C code, coefficients
    const: bool = False           # depends only on parameters/inputs: one scalar
    degree: int | None = None     # polynomial degree in t (None: not a polynomial)
    id: int = -1


class _ValuePrinter(C99CodePrinter):
    """Plain double C for the values of frozen quantities at the expansion point."""

    def __init__(self, names):
        super().__init__()
        self._names = names

    def _print_Symbol(self, expr):
        return self._names.get(expr, super()._print_Symbol(expr))

    def _print_frozen_sign(self, expr):
        return f"({self._print(expr.args[0])} >= 0.0 ? 1.0 : -1.0)"

    def _print_invariant(self, expr):
        return f"({self._print(expr.args[0])})"

    def _print_Function(self, expr):
        if isinstance(expr, sp.core.function.AppliedUndef):   # a C function of the model
            return f"{expr.func.__name__}({', '.join(self._print(a) for a in expr.args)})"
        return super()._print_Function(expr)

    def _print_Pow(self, expr):
        base, e = expr.as_base_exp()
        if e.is_Integer and 0 < int(e) <= 4:
            b = self.parenthesize(base, 100)
            return "*".join([b] * int(e))
        return super()._print_Pow(expr)


class RealTPrinter(C99CodePrinter):
    """C over real_t (model.c's double and complex-step builds): integer powers as
    products (no pow: exact complex step), type-generic <tgmath.h> sin/cos; invariants are
    their expression, frozen signs a comparison of the real part."""

    def _print_Pow(self, expr):
        base, exp = expr.as_base_exp()
        if exp.is_Integer:
            n = int(exp)
            b = self.parenthesize(base, 100)
            prod = "*".join([b] * abs(n))
            return prod if n > 0 else f"(1.0/({prod}))"
        if exp == sp.Rational(1, 2):
            return f"sqrt({self._print(base)})"
        if exp == sp.Rational(-1, 2):
            return f"(1.0/sqrt({self._print(base)}))"
        raise ValueError(f"non-integer power {expr} in generated code")

    def _print_Rational(self, expr):
        return f"({expr.p}.0/{expr.q}.0)"

    def _print_Integer(self, expr):
        return f"{int(expr)}.0"

    def _print_Function(self, expr):  # sin, cos: tgmath dispatches on real_t
        return super()._print_Function(expr).replace("sinl", "sin")

    def _print_frozen_sign(self, expr):
        return f"(RE({self._print(expr.args[0])}) >= 0.0 ? 1.0 : -1.0)"

    def _print_invariant(self, expr):
        return f"({self._print(expr.args[0])})"


def real_t_statements(definitions, assignments, printer=None, indent="    ") -> str:
    """C statements over real_t: ``const real_t name = expr;`` per definition (in order),
    then ``target = expr;`` per (target, expression) assignment."""
    pr = printer or RealTPrinter()
    lines = [f"{indent}const real_t {sym} = {pr.doprint(expr)};\n" for sym, expr in definitions]
    lines += [f"{indent}{target} = {pr.doprint(expr)};\n" for target, expr in assignments]
    return "".join(lines)


@dataclass
class TaylorProgram:
    """The Taylor recurrences of x' = f(t, x) for one model.

    Parameters
    ----------
    name : str
        C function name prefix (``<name>_taylor``).
    time : sympy.Symbol
        The independent variable (the FMU's time).
    states : list of (Symbol, str)
        The states in the FMU's state order, with their variable names.
    parameters : dict of Symbol -> str
        Symbols read from the FMU's variables (parameters, calculated parameters, inputs:
        constant over an integrator step), by variable name.
    """

    name: str
    time: sp.Symbol
    states: list
    parameters: dict
    nodes: list = field(default_factory=list)
    _memo: dict = field(default_factory=dict)
    _symbols: dict = field(default_factory=dict)
    _derivatives: dict = field(default_factory=dict)
    _integrals: list = field(default_factory=list)
    _state_index: dict = field(default_factory=dict)
    _defs: dict = field(default_factory=dict)

    def __post_init__(self):
        for i, (sym, _) in enumerate(self.states):
            self._state_index[sym] = i
            self._symbols[sym] = self._add(Node("state", data=i))
        self._symbols[self.time] = self._add(Node("time", degree=1))
        for sym, var in self.parameters.items():
            self._symbols[sym] = self._add(Node("param", data=var, const=True, degree=0))

    # ---- building ---------------------------------------------------------------------

    def define(self, sym: sp.Symbol, expr) -> None:
        """An intermediate quantity ``sym = expr`` (expr in earlier symbols)."""
        self._defs[sym] = sp.sympify(expr)
        self._symbols[sym] = self._node(self._defs[sym])

    def integral(self, sym: sp.Symbol, value, derivative) -> None:
        """``sym``: a function of t with the given value (an expression evaluated at the
        expansion point) and time derivative (an expression in the program's symbols)."""
        node = self._add(Node("integral", data=self.expand(value)))
        self._symbols[sym] = node
        self._integrals.append((node, sp.sympify(derivative)))

    def derivative(self, state: sp.Symbol, expr) -> None:
        """The right-hand side of ``state``."""
        self._derivatives[state] = sp.sympify(expr)

    def time_derivative(self, expr):
        """d/dt of an expression of the program's symbols, by the chain rule through the
        definitions (used for integrals of atan2 and the like)."""
        full = self.expand(expr)
        total = sp.diff(full, self.time)
        for sym, _ in self.states:
            total += sp.diff(full, sym) * self.expand(self._derivatives[sym])
        return total

    def expand(self, expr):
        """expr with the definitions substituted: in states, time and parameters."""
        expr = sp.sympify(expr)
        while True:
            nxt = expr.xreplace(self._defs)
            if nxt == expr:
                return expr
            expr = nxt

    def define_solve(self, M, b, prefix: str) -> list:
        """Symbols x with M x = b (M symmetric positive definite, e.g. a mass matrix:
        Gaussian elimination without pivoting), as definitions; returns x."""
        n = len(b)
        A = [[sp.sympify(M[i, j]) for j in range(n)] for i in range(n)]
        r = [sp.sympify(b[i]) for i in range(n)]
        def name(s, *idx):
            sym = sp.Symbol(f"{prefix}_{s}" + "".join(map(str, idx)))
            return sym
        for k in range(n):
            for i in range(k + 1, n):
                if A[i][k] == 0:
                    continue
                l = name("l", i, k)
                self.define(l, A[i][k] / A[k][k])
                for j in range(k + 1, n):
                    if A[k][j] != 0:
                        u = name("a", k + 1, i, j)
                        self.define(u, A[i][j] - l * A[k][j])
                        A[i][j] = u
                if r[k] != 0:
                    u = name("b", k + 1, i)
                    self.define(u, r[i] - l * r[k])
                    r[i] = u
        x = [None] * n
        for i in reversed(range(n)):
            xi = name("x", i)
            self.define(xi, (r[i] - sum((A[i][j] * x[j] for j in range(i + 1, n)),
                                        sp.S.Zero)) / A[i][i])
            x[i] = xi
        return x

    def _add(self, node: Node) -> int:
        key = (node.op, node.args, repr(node.data))
        if key in self._memo:
            return self._memo[key]
        node.id = len(self.nodes)
        self.nodes.append(node)
        self._memo[key] = node.id
        return node.id

    def _num(self, value) -> int:
        return self._add(Node("num", data=float(value), const=True, degree=0))

    def _n(self, i: int) -> Node:
        return self.nodes[i]

    def _lin(self, terms: list, offset: int | None) -> int:
        """sum c_i a_i + offset over non-constant a_i; c_i are constant node ids (None: 1),
        offset a constant node id or None."""
        if not terms:
            return offset if offset is not None else self._num(0.0)
        if len(terms) == 1 and offset is None and terms[0][0] is None:
            return terms[0][1]
        degrees = [self._n(a).degree for _, a in terms]
        degree = None if any(d is None for d in degrees) else max(degrees)
        args = tuple(x for c, a in terms for x in ((-1 if c is None else c), a))
        return self._add(Node("lin", args=args + ((-1 if offset is None else offset),),
                              degree=degree))

    def _cadd(self, a: int | None, b: int) -> int:
        return b if a is None else self._add(Node("cadd", args=(a, b), const=True,
                                                  degree=0))

    def _mul(self, a: int, b: int) -> int:
        na, nb = self._n(a), self._n(b)
        if na.const or nb.const:
            c, x = (a, b) if na.const else (b, a)
            if self._n(x).const:
                return self._add(Node("cmul", args=tuple(sorted((c, x))), const=True,
                                      degree=0))
            return self._lin([(c, x)], None)
        if a == b:
            return self._add(Node("sq", args=(a,), degree=None if na.degree is None
                                  else 2 * na.degree))
        a, b = sorted((a, b))
        degree = None if na.degree is None or nb.degree is None else na.degree + nb.degree
        return self._add(Node("mul", args=(a, b), degree=degree))

    def _div(self, a: int, b: int) -> int:
        na, nb = self._n(a), self._n(b)
        if nb.const:
            if na.const:
                return self._add(Node("cdiv", args=(a, b), const=True, degree=0))
            inv = self._add(Node("cdiv", args=(self._num(1.0), b), const=True, degree=0))
            return self._lin([(inv, a)], None)
        return self._add(Node("div", args=(a, b)))

    def _func(self, op: str, a: int, data=None) -> int:
        na = self._n(a)
        if na.const:
            return self._add(Node("c" + op, args=(a,), data=data, const=True, degree=0))
        if op in ("sin", "cos"):
            s = self._add(Node("sin", args=(a,)))
            c = self._add(Node("cos", args=(a,)))
            return s if op == "sin" else c
        return self._add(Node(op, args=(a,), data=data))

    def _pow(self, base: int, e) -> int:
        if e.is_Integer:
            n = int(e)
            if n == 0:
                return self._num(1.0)
            if n < 0:
                return self._div(self._num(1.0), self._pow(base, -e))
            if n == 1:
                return base
            half = self._pow(base, sp.Integer(n // 2))
            sq = self._mul(half, half)
            return self._mul(sq, base) if n % 2 else sq
        if e == sp.Rational(1, 2):
            return self._func("sqrt", base)
        if e == sp.Rational(-1, 2):
            return self._div(self._num(1.0), self._func("sqrt", base))
        return self._func("pow", base, float(e))

    def _node(self, expr) -> int:
        if expr in self._symbols:
            return self._symbols[expr]
        if expr.is_Number:
            return self._num(expr)
        if isinstance(expr, sp.Symbol):
            raise ValueError(f"symbol {expr} is neither a state, the time, a parameter nor "
                             "defined")
        if expr.is_Add:
            terms, offset = [], None
            for arg in expr.args:
                coeff, rest = arg.as_coeff_Mul()
                node = self._num(coeff) if rest == 1 else self._node(rest)
                c = None if coeff == 1 or rest == 1 else self._num(coeff)
                if self._n(node).const:
                    offset = self._cadd(offset, node if c is None else self._mul(c, node))
                else:
                    terms.append((c, node))
            return self._lin(terms, offset)
        if expr.is_Mul:
            coeff, rest = expr.as_coeff_Mul()
            factors = [self._node(f) for f in sp.Mul.make_args(rest)]
            consts = [f for f in factors if self._n(f).const]
            others = [f for f in factors if not self._n(f).const]
            scale = self._num(coeff) if coeff != 1 else None
            for c in consts:
                scale = c if scale is None else self._mul(scale, c)
            if not others:
                return scale if scale is not None else self._num(1.0)
            # oldest factors first: products that several terms share (a common scale
            # times the components of a vector) then come first and are reused
            others.sort()
            prod = others[0]
            for f in others[1:]:
                prod = self._mul(prod, f)
            return prod if scale is None else self._lin([(scale, prod)], None)
        if expr.is_Pow:
            base, e = expr.as_base_exp()
            return self._pow(self._node(base), e)
        if isinstance(expr, (sp.sin, sp.cos)):
            return self._func(type(expr).__name__, self._node(expr.args[0]))
        if isinstance(expr, (frozen_sign, invariant, sp.floor)):
            return self._add(Node("frozen", data=self.expand(expr), const=True, degree=0))
        raise ValueError(f"no Taylor rule for {type(expr).__name__}: {expr}")

    # ---- output ---------------------------------------------------------------------------

    def _finish(self):
        missing = [s for s, _ in self.states if s not in self._derivatives]
        if missing:
            raise ValueError(f"no derivative for {missing}")
        self._f = [self._node(self._derivatives[s]) for s, _ in self.states]
        self._g = [(node, self._node(d)) for node, d in self._integrals]

    @property
    def array_nodes(self) -> list[int]:
        """Nodes with a coefficient array (not constant, not states) that the derivatives
        need."""
        return [i for i in self._needed() if not self._n(i).const and self._n(i).op != "state"]

    def _needed(self) -> list[int]:
        """The nodes the derivatives depend on, in topological (creation) order."""
        derivative_of = dict(self._g)        # integral node -> its derivative's node
        seen, stack = set(), list(self._f)
        while stack:
            i = stack.pop()
            if i < 0 or i in seen:
                continue
            seen.add(i)
            n = self._n(i)
            stack.extend(n.args)
            if i in derivative_of:
                stack.append(derivative_of[i])
            if n.op == "sin":
                stack.append(self._memo[("cos", n.args, repr(None))])
            if n.op == "cos":
                stack.append(self._memo[("sin", n.args, repr(None))])
        return sorted(seen)

    def c_source(self, stride: str = "ODE_TAYLOR_STRIDE") -> str:
        """``static int <name>_taylor(double t, const double *v, int order, double *jet,
        double *work)``: jet[i * stride + k] = x_i,[k] for k = 0..order (jet[i * stride]
        is the state on entry), work: <NAME>_TAYLOR_NODES * stride doubles."""
        self._finish()
        arrays = self.array_nodes
        slot = {i: j for j, i in enumerate(arrays)}
        names = {}
        for n in self.nodes:
            if n.op == "state":
                names[n.id] = f"X{n.data}"
            elif n.const:
                names[n.id] = f"c{n.id}"
            else:
                names[n.id] = f"n{n.id}"
        state_names = {sym: f"v[VR_{var}]" for sym, var in self.states}
        value = _ValuePrinter({**state_names,
                               **{s: f"v[VR_{v}]" for s, v in self.parameters.items()},
                               self.time: "t"})
        out = [f"/* {self.work_arrays()} coefficient arrays */\n",
               f"ODE_TAYLOR_CLONES\nstatic int {self.name}_taylor(double t, const double *v, "
               "int order, double *jet, double *work)\n{\n    (void)t;\n"]
        needed = self._needed()
        for i in needed:                      # constants
            n = self._n(i)
            if n.const:
                out.append(f"    const double {names[i]} = {self._const_code(n, names, value)};\n")
        for i, _ in enumerate(self.states):
            out.append(f"    double *X{i} = jet + {i} * {stride};\n")
        for i in arrays:
            out.append(f"    double *{names[i]} = work + {slot[i]} * {stride};\n")
        # j a_j of the arguments of sin/cos (their rule sums j a_j c_{k-j})
        darg = self._sin_arguments(arrays)
        for j, a in enumerate(darg):
            out.append(f"    double *d{names[a]} = work + {len(arrays) + j} * {stride};\n")
        for i in arrays:
            if self._n(i).op in ("div", "pow", "sqrt"):
                out.append(f"    double r{i} = 0.0;\n")
        integrals = [(node, g) for node, g in self._g if node in needed]
        for node, _ in integrals:
            out.append(f"    {names[node]}[0] = {value.doprint(self._n(node).data)};\n")
        # the states' coefficients of order k + 1 take the nodes' of order k: order - 1 is
        # the last the jet needs (order 0 still evaluates the expansion point)
        out.append("    const int last = order > 1 ? order - 1 : 0;\n")
        out.append("    for (int k = 0; k <= last; k++) {\n")
        out.append("        if (k == 0) {\n")
        for i in arrays:
            out.append(self._value_code(self._n(i), names))
        for a in darg:
            out.append(f"            d{names[a]}[0] = 0.0;\n")
        out.append("        } else {\n")
        out.append("            const double rk = 1.0 / k;\n            (void)rk;\n")
        sums, half = self._sums(arrays, names)
        if sums or half:
            accs = [acc for acc, _ in sums + half]
            for chunk in range(0, len(accs), 8):
                out.append("            double " + ", ".join(
                    f"{a} = 0.0" for a in accs[chunk:chunk + 8]) + ";\n")
        # a loop per group of sums: the accumulators of a group stay in registers
        for condition, terms in (("j < k", sums), ("2 * j < k", half)):
            for start in range(0, len(terms), ACCUMULATORS):
                group = terms[start:start + ACCUMULATORS]
                out.append(f"            for (int j = 1; {condition}; j++) {{\n")
                if any("dj" in term for _, term in group):
                    out.append("                const double dj = (double)j;\n")
                out += [f"                {acc} += {term};\n" for acc, term in group]
                out.append("            }\n")
        for i in arrays:
            out.append(self._code(self._n(i), names))
        for a in darg:
            out.append(f"            d{names[a]}[k] = k * {names[a]}[k];\n")
        out.append("        }\n")
        out.append("        if (k == order) break;\n")
        out.append("        const double rk1 = 1.0 / (k + 1);\n")
        for i, f in enumerate(self._f):
            out.append(f"        X{i}[k + 1] = {self._coef(f, 'k', names)} * rk1;\n")
        if integrals:                 # their order k + 1 is used by the nodes' order k + 1
            out.append("        if (k < last) {\n")
            for node, g in integrals:
                out.append(f"            {names[node]}[k + 1] = "
                           f"{self._coef(g, 'k', names)} * rk1;\n")
            out.append("        }\n")
        out.append("    }\n")
        for i in needed:
            if self._n(i).const:
                out.append(f"    (void){names[i]};\n")
        out.append("    return 0;\n}\n")
        return "".join(out)

    def _sums(self, arrays, names):
        """The sums over j = 1..k-1 of the order-k rules (they use only coefficients below
        k, so one loop computes them for every node): (accumulator, term) pairs of the full
        loop and of the half loop (2 j < k, the symmetric sums of squares and roots)."""
        full, half = [], []
        for i in arrays:
            n = self._n(i)
            a = [names.get(x) for x in n.args]
            N = names[i]
            if n.op == "mul" and self._short(n) is None:
                full.append((f"s{i}", f"{a[0]}[j] * {a[1]}[k - j]"))
            elif n.op == "sq":
                half.append((f"s{i}", f"{a[0]}[j] * {a[0]}[k - j]"))
            elif n.op == "div":
                full.append((f"s{i}", f"{a[1]}[j] * {N}[k - j]"))
            elif n.op == "sqrt":
                half.append((f"s{i}", f"{N}[j] * {N}[k - j]"))
            elif n.op == "pow":
                full.append((f"s{i}", f"{a[0]}[k - j] * {N}[j]"))
                full.append((f"q{i}", f"dj * {a[0]}[k - j] * {N}[j]"))
            elif n.op == "sin" and self._n(n.args[0]).degree != 1:
                C = names[self._memo[("cos", n.args, repr(None))]]
                full.append((f"s{i}", f"d{a[0]}[j] * {C}[k - j]"))
                full.append((f"c{i}", f"d{a[0]}[j] * {N}[k - j]"))
        return full, half

    def _sin_arguments(self, arrays) -> list[int]:
        """Operands of sin/cos nodes that need the series j a_j (not linear in t)."""
        out = []
        for i in arrays:
            n = self._n(i)
            if n.op == "sin" and self._n(n.args[0]).degree != 1 and n.args[0] not in out:
                out.append(n.args[0])
        return out

    def work_arrays(self) -> int:
        """Coefficient arrays of the workspace."""
        arrays = self.array_nodes
        return max(len(arrays) + len(self._sin_arguments(arrays)), 1)

    def _short(self, n: Node):
        """For a product with a polynomial factor: (polynomial operand, other, degree)."""
        da, db = self._n(n.args[0]).degree, self._n(n.args[1]).degree
        if da is None and db is None:
            return None
        if db is None or (da is not None and da <= db):
            return n.args[0], n.args[1], da
        return n.args[1], n.args[0], db

    def _value_code(self, n: Node, names) -> str:
        """Coefficient 0 of a node: its value at the expansion point."""
        N = names[n.id]
        a = [names[x] if x >= 0 else None for x in n.args]
        ind = "            "
        if n.op == "time":
            return f"{ind}{N}[0] = t;\n"
        if n.op == "integral" or n.op == "cos":
            return ""
        if n.op == "lin":
            return self._lin_code(n, names, "0")
        if n.op == "mul":
            return f"{ind}{N}[0] = {a[0]}[0] * {a[1]}[0];\n"
        if n.op == "sq":
            return f"{ind}{N}[0] = {a[0]}[0] * {a[0]}[0];\n"
        if n.op == "div":
            num = f"{a[0]}[0]" if not self._n(n.args[0]).const else a[0]
            return (f"{ind}r{n.id} = 1.0 / {a[1]}[0];\n"
                    f"{ind}{N}[0] = {num} * r{n.id};\n")
        if n.op == "sqrt":       # sqrt(0) (e.g. |h| at rest) has no series: kept at 0
            return (f"{ind}{N}[0] = sqrt({a[0]}[0]);\n"
                    f"{ind}r{n.id} = {N}[0] > 0.0 ? 0.5 / {N}[0] : 0.0;\n")
        if n.op == "pow":
            return (f"{ind}{N}[0] = pow({a[0]}[0], {n.data!r});\n"
                    f"{ind}r{n.id} = 1.0 / {a[0]}[0];\n")
        if n.op == "sin":
            C = names[self._memo[("cos", n.args, repr(None))]]
            # one sincos call (integrators.h)
            return f"{ind}ode_sin_cos({a[0]}[0], &{N}[0], &{C}[0]);\n"
        raise AssertionError(n.op)

    def _lin_code(self, n: Node, names, k: str) -> str:
        a = [names[x] if x >= 0 else None for x in n.args]
        line = ""
        for c, x, ci in zip(a[0:-1:2], a[1:-1:2], n.args[0:-1:2]):
            unit = self._n(ci).data if ci >= 0 and self._n(ci).op == "num" else None
            if c is None or unit == 1.0:
                line += f" + {x}[{k}]"
            elif unit == -1.0:
                line += f" - {x}[{k}]"
            else:
                line += f" + {c} * {x}[{k}]"
        line = line[3:] if line.startswith(" + ") else "-" + line[3:]
        if a[-1] and k == "0":
            line += f" + {a[-1]}"
        return f"            {names[n.id]}[{k}] = {line};\n"

    def _coef(self, i: int, k: str, names) -> str:
        n = self._n(i)
        if n.const:
            return f"({k} == 0 ? {names[i]} : 0.0)"
        return f"{names[i]}[{k}]"

    def _const_code(self, n: Node, names, value) -> str:
        a = [names[x] if x >= 0 else None for x in n.args]
        if n.op == "num":
            return repr(n.data)
        if n.op == "param":
            return f"v[VR_{n.data}]"
        if n.op == "frozen":
            return value.doprint(n.data)
        if n.op == "cmul":
            return f"{a[0]} * {a[1]}"
        if n.op == "cdiv":
            return f"{a[0]} / {a[1]}"
        if n.op == "cadd":
            return f"{a[0]} + {a[1]}"
        if n.op in ("csin", "ccos", "csqrt"):
            return f"{n.op[1:]}({a[0]})"
        if n.op == "cpow":
            return f"pow({a[0]}, {n.data!r})"
        raise AssertionError(n.op)

    def _code(self, n: Node, names) -> str:
        """Coefficient k >= 1 of a node, from the sums over j = 1..k-1 (see _sums) and the
        terms with coefficient k of the operands (computed before it)."""
        N = names[n.id]
        i = n.id
        a = [names[x] if x >= 0 else None for x in n.args]
        ind = "            "
        if n.op == "time":
            return f"{ind}{N}[k] = k == 1 ? 1.0 : 0.0;\n"
        if n.op in ("integral", "cos"):
            return ""   # integrals with the states, cos with its sin
        if n.op == "lin":
            return self._lin_code(n, names, "k")
        if n.op == "mul":
            short = self._short(n)
            if short is None:
                return (f"{ind}{N}[k] = s{i} + {a[0]}[0] * {a[1]}[k] + {a[0]}[k] * "
                        f"{a[1]}[0];\n")
            p, q, d = short
            P, Q = names[p], names[q]
            terms = " + ".join(f"(k >= {j} ? {P}[{j}] * {Q}[k - {j}] : 0.0)" if j else
                               f"{P}[0] * {Q}[k]" for j in range(d + 1))
            return f"{ind}{N}[k] = {terms};\n"
        if n.op == "sq":
            A = a[0]
            return (f"{ind}{N}[k] = 2.0 * (s{i} + {A}[0] * {A}[k]) + "
                    f"(k % 2 == 0 ? {A}[k / 2] * {A}[k / 2] : 0.0);\n")
        if n.op == "div":
            num = f"{a[0]}[k]" if not self._n(n.args[0]).const else "0.0"
            return f"{ind}{N}[k] = ({num} - s{i} - {a[1]}[k] * {N}[0]) * r{i};\n"
        if n.op == "sqrt":
            return (f"{ind}{N}[k] = ({a[0]}[k] - 2.0 * s{i} - (k % 2 == 0 ? {N}[k / 2] * "
                    f"{N}[k / 2] : 0.0)) * r{i};\n")
        if n.op == "pow":
            e = n.data
            return (f"{ind}{N}[k] = ({e!r} * k * ({a[0]}[k] * {N}[0] + s{i}) - "
                    f"{1.0 + e!r} * q{i}) * r{i} * rk;\n")
        if n.op == "sin":
            C = names[self._memo[("cos", n.args, repr(None))]]
            A = a[0]
            if self._n(n.args[0]).degree == 1:
                return (f"{ind}{N}[k] = {A}[1] * {C}[k - 1] * rk;\n"
                        f"{ind}{C}[k] = -{A}[1] * {N}[k - 1] * rk;\n")
            return (f"{ind}{N}[k] = s{i} * rk + {A}[k] * {C}[0];\n"
                    f"{ind}{C}[k] = -c{i} * rk - {A}[k] * {N}[0];\n")
        raise AssertionError(n.op)

    def table(self) -> dict:
        """The program as data: ``nodes`` (op, operand ids, data: a number, a variable
        name, an exponent, or for ``frozen`` and ``integral`` a Python expression in the
        variables' names, ``frozen_sign`` and ``invariant``), ``derivatives`` (the node of
        each state's right-hand side), ``integrals`` (node, derivative node), ``states``,
        ``time`` (the name of the independent variable in those expressions)."""
        self._finish()
        rows = []
        for n in self.nodes:
            data = n.data
            if isinstance(data, sp.Basic):     # a Python expression in variable names
                data = sp.sstr(data)
            rows.append((n.op, n.args, data))
        needed = set(self._needed())
        return {"states": [var for _, var in self.states],
                "time": str(self.time),
                "nodes": rows,
                "derivatives": list(self._f),
                "integrals": [(a, b) for a, b in self._g if a in needed]}


def generated_files(variants, generator: str, guard: str) -> tuple[str, str]:
    """The C header and the Python tables of a model's Taylor programs.

    ``variants``: (program, conditions) pairs, conditions a dict of FMU variable -> value
    for which the program (specialized by derive.py) applies, the last one general ({}).
    The header has one ``<name>_taylor()`` per program (double only), ``<MODEL>_taylor()``
    that picks the first whose conditions hold, and ``<MODEL>_TAYLOR_NODES`` (the largest
    workspace); the Python module ``PROGRAMS`` (name -> table, with its "conditions"), in
    the order of the choice."""
    import pprint

    if variants[-1][1]:
        raise ValueError("the last variant must apply always (no conditions)")
    sources = [p.c_source() for p, _ in variants]
    model = generator.split("/")[-2]
    nodes = max(p.work_arrays() for p, _ in variants)
    # the choice is versioned too: a program called once is inlined into it
    choice = [f"ODE_TAYLOR_CLONES\nstatic int {model}_taylor(double t, const double *v, "
              "int order, double *jet,"
              " double *work)\n{\n"]
    for program, conditions in variants:
        call = f"return {program.name}_taylor(t, v, order, jet, work);"
        if conditions:
            test = " && ".join(f"v[VR_{var}] == {float(value)!r}"
                               for var, value in conditions.items())
            choice.append(f"    if ({test}) {call}\n")
        else:
            choice.append(f"    {call}\n}}\n")
    c = (f"/* GENERATED by {generator} -- do not edit; regenerate with\n"
         f" *     python {generator}\n"
         " * Taylor coefficients of the model's right-hand side (fmu_src/common/taylor_gen.py):"
         "\n * the recurrences of its elementary operations, double only. */\n"
         f"#ifndef {guard}\n#define {guard}\n\n#include <math.h>\n\n#include \"integrators.h\"\n\n"
         f"/* coefficient arrays of the largest program */\n#define {model.upper()}_TAYLOR_NODES {nodes}\n\n"
         + "\n".join(sources)
         + "\n/* the program specialized for what the parameters and inputs make zero */\n"
         + "".join(choice) + "\n#endif\n")
    tables = {p.name: dict(p.table(), conditions=dict(cond)) for p, cond in variants}
    py = (f'"""GENERATED by {generator} -- do not edit; regenerate with\n'
          f"    python {generator}\n\n"
          "The elementary operations of the model's right-hand side, as data (the programs\n"
          "that fmu_src/common/taylor_gen.py turns into Taylor recurrences), each with the\n"
          "parameter and input values it is specialized for (the first that applies is\n"
          'used): for tests and benchmarks. Not used by the package itself."""\n\n'
          "PROGRAMS = " + pprint.pformat(tables, width=88, compact=True, sort_dicts=False)
          + "\n")
    return c, py


def write_generated(files: dict, check: bool) -> int:
    """Write the generated files (path -> text), or with ``check`` only say whether the
    committed ones are what the derivation produces; the exit code of a derive.py."""
    stale = [p.name for p, t in files.items() if not p.exists() or p.read_text() != t]
    if check:
        print("out of date: " + ", ".join(stale) if stale else "generated files are up to date")
        return 1 if stale else 0
    for p, t in files.items():
        p.write_text(t)
    print("wrote", ", ".join(p.name for p in files), "(changed: " + (", ".join(stale) or "none")
          + ")")
    return 0
