"""The stability analyses of our tether models, built on :mod:`spintether_fmu.cosim.stability`: the
parameter sets of the sources, symmetries, mode labels and the quantities the papers plot.

Two-bar and one-bar tethers (Peláez et al.; spec ``two_bar.md``): the periodic orbit that
replaces the local vertical when a current flows, by half-period shooting with the mirror
symmetry ``(θ, φ)(ν + π) = (θ, −φ)(ν)``, its monodromy matrix and multipliers, and
``σ = (|λ| − 1)/ε³``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from .published import PROSEDS_MASS_RATIOS
from .stability import Flow, linearize, periodic_orbit, state_names
from .sweep import PeriodicOrbitProblem

__all__ = [
    "TWO_PI", "TWO_BAR_SYMMETRY", "ONE_BAR_SYMMETRY", "PROSEDS", "PROSEDS_ROUNDED",
    "uniform_tether", "two_bar_modes", "one_bar_modes", "two_bar_problem",
    "one_bar_problem", "sigma", "inclination_parts", "TWO_BAR_STEP", "TWO_BAR_ORDER",
    "ONE_BAR_STEP", "ONE_BAR_ORDER", "FD_STEP", "orbit_fourier",
    "orbit_expansion", "orbit_normal", "euler_of_normal", "normal_of_euler", "SpinPlaneMap",
]

TWO_PI = 2 * math.pi

#: x(ν + π) = P x(ν): θ's and their rates keep their sign, φ's and their rates flip
TWO_BAR_SYMMETRY = (1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0)
ONE_BAR_SYMMETRY = (1.0, -1.0, 1.0, -1.0)

#: The fixed-step shooting runs (``cs_fixed_step``): the two-bar and one-bar FMUs
#: integrate by Gragg-Bulirsch-Stoer extrapolation of a fixed order in equal steps, and the
#: monodromy is differenced with relative step FD_STEP (times the states' nominals; about
#: the cube root of the runs' rounding noise, ~1e-14 of the nominals, where the
#: differences' truncation and rounding errors balance).
#: Two-bar (lateral frequencies ω ≈ 9): order 12 in steps of π/40 (1480 right-hand sides
#: per half orbit); multipliers within 1.7e-9 (relative) of the variational equations and
#: |det M − 1| ≤ 3.4e-9 at seven points of the Fig. 5 range (three of them in
#: tests/test_stability_two_bar.py). One-bar (ω ≤ 2): order 10 in steps of π/20,
#: multipliers within 1.1e-10.
TWO_BAR_STEP = math.pi / 40
TWO_BAR_ORDER = 12
ONE_BAR_STEP = math.pi / 20
ONE_BAR_ORDER = 10
FD_STEP = 3e-5

#: ProSEDS (paper, Fig. 3): L1 = 5 km conductive (10 kg), L2 = 10 km inert (2 kg),
#: m_B = 20.4 kg; ε2 = 0. The unrounded mass ratios give the paper's ω* values and the
#: digits of its periodic solution (eqs. 12-15; reproduction report, section 2).
PROSEDS = {"Lambda": 1 / 3, "delta1": 10 / 20.4, "delta2": 2 / 20.4}
#: the mass ratios as the paper prints them, δ1 ≃ 0.49, δ2 ≃ 0.098 (its ω2, ω4 example)
PROSEDS_ROUNDED = {"Lambda": 1 / 3, "delta1": PROSEDS_MASS_RATIOS.values[0],
                   "delta2": PROSEDS_MASS_RATIOS.values[1]}


def uniform_tether(delta: float) -> dict:
    """Tether conductive over its whole length (paper, eqs. 16-19): Λ = 1/2,
    δ1 = δ2 = δ/2 (δ = m_T/m_B), f_e = 1/2; the current is ε1 = ε2 = ε."""
    return {"Lambda": 0.5, "delta1": delta / 2, "delta2": delta / 2, "fe2": 0.5}


def _modal_basis(model: str, parameters: Mapping[str, float], names_by_frequency):
    """Normal modes of the unforced linearization at the local vertical: eigenvectors as
    columns, each named after its frequency (``names_by_frequency``: list of
    (frequency, name) sorted by frequency)."""
    lin = linearize(model, np.zeros(len(state_names(model))), parameters=dict(parameters))
    lam, vec = np.linalg.eig(lin.A)
    freqs = np.abs(lam.imag)
    ranks = np.argsort(np.argsort(freqs, kind="stable"), kind="stable") // 2
    names = [names_by_frequency[r] for r in ranks]
    return vec, names


def two_bar_modes(parameters: Mapping[str, float]):
    """(basis, names) for :func:`spintether_fmu.cosim.stability.label_modes`: the four pairs of normal
    modes of the unforced two-bar tether, by increasing frequency √3 (rigid in-plane),
    2 (rigid out-of-plane), ω2 (lateral in-plane), ω4 (lateral out-of-plane)."""
    return _modal_basis("TwoBarTether", parameters, ["rigid in-plane", "rigid out-of-plane",
                                                     "lateral in-plane",
                                                     "lateral out-of-plane"])


def one_bar_modes():
    return _modal_basis("OneBarTether", {}, ["in-plane", "out-of-plane"])


def two_bar_problem(parameters: Mapping[str, float], *, step: float = TWO_BAR_STEP,
                    scheme: str = "central", labels: bool = True) -> PeriodicOrbitProblem:
    """The periodic orbit and multipliers of the two-bar tether; grid points give
    ``inclination`` [rad], ``eps1``, ``eps2`` (and any other parameter)."""
    modes = two_bar_modes(parameters) if labels else None
    return PeriodicOrbitProblem("TwoBarTether", TWO_PI, dict(parameters),
                                symmetry=TWO_BAR_SYMMETRY, fixed_step=step,
                                order=TWO_BAR_ORDER, fd_step=FD_STEP, scheme=scheme,
                                modes=modes)


def one_bar_problem(*, step: float = ONE_BAR_STEP, scheme: str = "central"
                    ) -> PeriodicOrbitProblem:
    return PeriodicOrbitProblem("OneBarTether", TWO_PI, {}, symmetry=ONE_BAR_SYMMETRY,
                                fixed_step=step, order=ONE_BAR_ORDER, fd_step=FD_STEP,
                                scheme=scheme, modes=one_bar_modes())


def sigma(multipliers, eps: float) -> np.ndarray:
    """The paper's third-order coefficient ``σ = (|λ| − 1)/ε³``."""
    return (np.abs(np.asarray(multipliers)) - 1.0) / eps**3


def orbit_fourier(flow: Flow, x0, names, harmonics: int = 5, samples: int = 64,
                  period: float = TWO_PI) -> dict:
    """Fourier coefficients of ``names`` along the periodic orbit through ``x0`` (at
    ``t = 0``): ``{(name, n, "cos"|"sin"): value}`` with ``u(ν) = c0 + Σ (a_n cos nν +
    b_n sin nν)``, from ``samples`` equispaced points (FFT)."""
    times = np.linspace(0.0, period, samples + 1)
    values = flow.trajectory(x0, times, names)[:-1]
    spectrum = np.fft.rfft(values, axis=0) / samples
    out = {}
    for j, name in enumerate(names):
        out[(name, 0, "cos")] = spectrum[0, j].real
        for n in range(1, harmonics + 1):
            out[(name, n, "cos")] = 2 * spectrum[n, j].real
            out[(name, n, "sin")] = -2 * spectrum[n, j].imag
    return out


def orbit_expansion(model: str, parameters: Mapping[str, float], current, *,
                    symmetry=TWO_BAR_SYMMETRY, names=("theta1", "phi1", "theta2", "phi2"),
                    order: int = 5, harmonics: int = 5, eps_max: float = 0.2,
                    nodes: int = 14, step: float = math.pi / 80) -> dict:
    """The ε-expansion of the exact periodic orbit: ``{(name, n, cos|sin): [a_0, …,
    a_order]}`` with each Fourier coefficient ``= Σ_k a_k ε^k``.

    ``current(ε)`` gives the inputs (e.g. ``{"eps1": ε}``). The orbit is computed exactly
    (shooting) at ``nodes`` Chebyshev points of ``[−eps_max, eps_max]``, by continuation
    from ε = 0, and each Fourier coefficient is fitted by a polynomial of degree
    ``nodes − 1`` (exact interpolation: the error is that of the orbits, ~1e-12, divided by
    ``eps_max^k``, plus the series' tail beyond degree ``nodes − 1``)."""
    flow = Flow(model, parameters, current(0.0), fixed_step=step, order=TWO_BAR_ORDER)
    try:
        eps = eps_max * np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes)
        coeffs = []
        for branch in (eps[eps > 0][::-1], eps[eps < 0]):     # continuation out from 0
            x, jac = np.zeros(flow.n), None
            for e in branch:
                flow.set(inputs=current(e))
                orbit = periodic_orbit(flow, TWO_PI, x, symmetry=symmetry, jacobian=jac,
                                       tol=1e-13)
                x, jac = orbit.x0, orbit.half_map
                coeffs.append((e, orbit_fourier(flow, x, list(names), harmonics)))
        coeffs.sort(key=lambda c: c[0])
        e = np.array([c[0] for c in coeffs])
        V = np.vander(e, nodes, increasing=True)
        return {key: np.linalg.solve(V, np.array([c[1][key] for c in coeffs]))[: order + 1]
                for key in coeffs[0][1]}
    finally:
        flow.close()


# ---- spinning tether: the averaged model's one-orbit map on the sphere ---------------------

def inclination_parts(expansions, comp: str, n: int, kind: str, power: int, factors,
                      scale: float) -> list[float]:
    """Split an ε-expansion coefficient into the paper's inclination terms.

    ``expansions`` maps inclinations [deg] to :func:`orbit_expansion` results; the
    coefficient of ``ε^power`` in harmonic ``n`` (``kind`` "cos"/"sin") of ``comp`` is
    written as ``scale · Σ_k c_k cos^p_k i sin^q_k i`` with ``factors = [(p_k, q_k)]``.
    Returns the ``c_k`` (one equation per inclination); with a single factor, its value
    from each inclination separately (they agree if the form is right)."""
    rows, rhs = [], []
    for deg, ex in expansions.items():
        ci, si = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        rows.append([ci**p * si**q for p, q in factors])
        rhs.append(ex[(comp, n, kind)][power] / scale)
    if len(factors) == 1:
        return [b / row[0] for b, row in zip(rhs, rows)]
    k = len(factors)
    return list(np.linalg.solve(np.array(rows[:k]), np.array(rhs[:k])))


def orbit_normal(inclination: float) -> np.ndarray:
    """``k_O = (0, −sin i, cos i)`` in the inertial frame (RAAN = 0, spec)."""
    return np.array([0.0, -math.sin(inclination), math.cos(inclination)])


def euler_of_normal(k) -> tuple[float, float]:
    """3-1-3 angles (θ, β) with ``k_B = (sin θ sin β, −cos θ sin β, cos β)``."""
    k = np.asarray(k, float) / np.linalg.norm(k)
    return math.atan2(k[0], -k[1]), math.acos(max(-1.0, min(1.0, k[2])))


def normal_of_euler(theta: float, beta: float) -> np.ndarray:
    return np.array([math.sin(theta) * math.sin(beta), -math.cos(theta) * math.sin(beta),
                     math.cos(beta)])


class SpinPlaneMap:
    """The one-orbit map ``k_B(ν = 0) ↦ k_B(ν = 2π)`` (``orbits = n``: its n-th iterate) of
    the averaged model
    (``SpinPlaneAveraged``, started at perigee) on the unit sphere, at fixed spin rate
    ``Ω`` (constant without current). The map is area preserving (spec); its fixed points
    are the spin plane's equilibria and one-orbit periodic motions, classified by the
    multipliers of its 2×2 Jacobian in a tangent-plane (gnomonic) chart.

    The FMU is started through its parameters ``theta0, beta0`` (its states have calculated
    initial values) and read through its unit-vector outputs ``kB_x, kB_y, kB_z``, so the
    map is regular at the poles too.
    """

    def __init__(self, inclination: float, eccentricity: float, spin_rate: float,
                 parameters: Mapping[str, float] | None = None, current: float = 0.0,
                 step: float = TWO_PI / 500, fd_step: float = 1e-5, orbits: int = 1):
        self.orbits = int(orbits)
        self.inclination, self.eccentricity, self.spin_rate = inclination, eccentricity, \
            spin_rate
        self.flow = Flow("SpinPlaneAveraged", {"inclination": inclination,
                                               "eccentricity": eccentricity,
                                               "spin_rate0": spin_rate, **(parameters or {})},
                         {"current": current}, start=("theta0", "beta0"),
                         observe=("kB_x", "kB_y", "kB_z"), fixed_step=step)
        self.h = fd_step

    def __call__(self, k) -> np.ndarray:
        return self.flow(euler_of_normal(k), 0.0, TWO_PI * self.orbits)

    @staticmethod
    def tangent_basis(k) -> tuple[np.ndarray, np.ndarray]:
        k = np.asarray(k, float)
        a = np.eye(3)[np.argmin(np.abs(k))]
        e1 = np.cross(k, a)
        e1 /= np.linalg.norm(e1)
        return e1, np.cross(k, e1)

    def chart(self, k):
        """``u ↦ g(u)``: the map in the gnomonic chart centred on ``k`` (``u`` and ``g``
        tangent-plane coordinates; a fixed point of the map is ``g(u) = u``)."""
        k = np.asarray(k, float) / np.linalg.norm(k)
        e1, e2 = self.tangent_basis(k)

        def g(u):
            y = self(k + u[0] * e1 + u[1] * e2)
            return np.array([e1 @ y, e2 @ y]) / (k @ y)

        return g, (k, e1, e2)

    def jacobian(self, k) -> np.ndarray:
        """2×2 Jacobian of the map at a fixed point ``k``, in its tangent chart."""
        g, _ = self.chart(k)
        J = np.empty((2, 2))
        for j in range(2):
            du = np.zeros(2)
            du[j] = self.h
            J[:, j] = (g(du) - g(-du)) / (2 * self.h)
        return J

    def fixed_point(self, guess, tol: float = 1e-11, max_iter: int = 30,
                    max_step: float = 0.3):
        """Newton's method in tangent charts re-centred at every iterate; returns a
        :class:`spintether_fmu.cosim.stability.FixedPoint` (``x`` = the unit vector ``k_B``) or None if
        Newton does not converge from ``guess``."""
        from .stability import FixedPoint

        k = np.asarray(guess, float) / np.linalg.norm(guess)
        for it in range(max_iter):
            g, (k, e1, e2) = self.chart(k)
            r = g(np.zeros(2))
            if np.max(np.abs(r)) < tol:
                J = self.jacobian(k)
                return FixedPoint(k, J, np.linalg.eigvals(J), float(np.max(np.abs(r))), it)
            J = np.empty((2, 2))
            for j in range(2):
                du = np.zeros(2)
                du[j] = self.h
                J[:, j] = (g(du) - g(-du)) / (2 * self.h)
            try:
                du = np.linalg.solve(J - np.eye(2), -r)
            except np.linalg.LinAlgError:
                return None
            norm = np.linalg.norm(du)
            if norm > max_step:
                du *= max_step / norm
            k = k + du[0] * e1 + du[1] * e2
            k /= np.linalg.norm(k)
        return None

    def fixed_points(self, starts: int = 120, tol: float = 1e-11) -> list:
        """Fixed points found by Newton from ``starts`` points spread evenly on the sphere
        (Fibonacci lattice) plus ``±k_O``, duplicates merged."""
        golden = math.pi * (3 - math.sqrt(5))
        seeds = [orbit_normal(self.inclination), -orbit_normal(self.inclination)]
        for j in range(starts):
            z = 1 - 2 * (j + 0.5) / starts
            r = math.sqrt(1 - z * z)
            seeds.append(np.array([r * math.cos(golden * j), r * math.sin(golden * j), z]))
        found = []
        for s in seeds:
            fp = self.fixed_point(s, tol=tol)
            if fp is not None and all(np.linalg.norm(fp.x - f.x) > 1e-6 for f in found):
                found.append(fp)
        return found

    def close(self) -> None:
        self.flow.close()
